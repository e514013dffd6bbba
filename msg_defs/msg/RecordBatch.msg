# Per-step messages for the recorder, many steps in one delivery (docs/graph.md, "Batches").
# A producer (plant, planner, controller) sends what only the recorder needs (momentum, the
# controller's terms, the identifier state, its copies of the reference and the torque, ...)
# every graph.batch_steps steps instead of one delivery per message and step. Part i is the
# CDR bytes data[ends[i-1]:ends[i]] (ends[-1] = 0) of one message on topic topics[keys[i]],
# logged at stamps_ns[i]: exactly the bytes that topic carries, so the bag holds what one
# delivery per message would have given it, byte for byte.

# the node that sent it: plant, planner or controller
string producer
# batches this producer sent before this one (a gap means a lost batch)
uint32 sequence
# the topic names the parts belong to
string[] topics
# per part: index into topics
uint8[] keys
# per part: its log time (ns of simulated time, the step it belongs to)
int64[] stamps_ns
# per part: the end offset of its bytes in data
uint32[] ends
# the parts' CDR bytes (each with its 4-byte encapsulation header), back to back
uint8[] data
