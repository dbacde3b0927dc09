"""File formats other tools read: the ROS map_server pair and g2o pose graphs.

Each module takes plain data (an ``OccupancyGrid``; node poses and edges), never an engine.
"""
