"""Grid and Monte Carlo sweeps of the in-process simulator on Dask (issue 13).

``spec`` expands and validates a sweep file into cases, ``case`` runs one case into a row,
``runner`` schedules the cases on ``dask.distributed``, ``results`` stores rows as they finish,
``report`` draws the figures and lists the worst cases.
"""
