"""Simulation of drives: roads, speed profiles, scenarios, sensors, and independent plants.

``liftoff_sim`` writes the drives the warning is tested on. It never imports rclpy.
"""
