"""On-board liftoff warning service: the pure monitor core, the ROS 2 adapter and tools."""

__version__ = "0.1.0"
