"""The camera tracker's image side: sources, the thesis front end, backends, overlays.

=====================  ======================================================  ========
module                 job                                                     imports
=====================  ======================================================  ========
``sources``            camera (live, newest frame), video, image folder        cv2
``face``               Haar face near the last one, Kalman filter on its box   cv2
``skin``               Lab a/b skin histogram learnt from the face             cv2
``foreground``         MOG2 foreground as a weight on the skin likelihood      cv2
``hands``              skin blobs, hand proposals, left/right assignment       cv2
``front_end``          the stages above: frame -> BodyMeasurement              cv2
``kalman``             constant-velocity Kalman filter                         numpy
``estimator``          the PoseEstimator interface (measurement -> pose)       --
``flat_pose``          the flat stand-in estimator (fixed body model)          numpy
``camera_pose``        the camera in the field frame (NED); user_ned      numpy
``pipeline``           backends and the per-frame loop, stage timings          cv2
``backends``           ``--backend thesis | flat | blazepose``                 cv2
``blazepose``          MediaPipe Pose via a worker in its own environment      cv2
``blazepose_worker``   the worker (runs in ``.venv-blazepose``)                mediapipe
``overlay``            annotated frames and the ``--view`` video               cv2
=====================  ======================================================  ========

Nothing is imported here, so that the numpy-only modules (``kalman``, ``estimator``,
``flat_pose``, ``camera_pose``) load without OpenCV; ``pipeline`` and what builds on it
import it through the front end.
"""
