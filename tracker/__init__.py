"""Sources of joint frames: recordings on disk, importers of public datasets, scripted mimes,
and the camera tracker (:mod:`tracker.camera`, ``pantomime track``). A tracker is just
another publisher of joint frames."""
