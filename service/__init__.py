"""The product a user runs: joints in over Zenoh, behaviours out over Zenoh and REST, the drone
flown through MAVSDK; and the ``pantomime`` command line."""
