"""The ``pantomime`` command: one entry point, and the commands of the offline tools.

Its own package because it sits above everything: the demo starts the simulator, the
service and a scripted tracker together. The long-running pieces keep their thin CLIs beside
their ``main`` (``service.main``, ``sim.cli``, ``tracker.cli``); this package only
dispatches to them.
"""
