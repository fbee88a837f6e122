"""A software-in-the-loop MAVLink quadrotor that MAVSDK can fly, and its behaviour recordings."""
