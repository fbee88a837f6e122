"""Offline evaluation: datasets, the thesis's tables, reports and figures.

Apart from the running service (``service/``) because none of it runs when a drone flies:
it reads datasets, fits many models, writes JSON and PNG. The numbers themselves come from
the pure functions of :mod:`recogniser.evaluation`; this package adds the I/O around them.
"""
