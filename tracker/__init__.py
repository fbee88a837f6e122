"""Sources of joint frames: recordings on disk, importers of public datasets, scripted mimes,
and (later) the camera tracker. A tracker is just another publisher of joint frames."""
