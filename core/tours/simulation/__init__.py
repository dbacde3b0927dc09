"""The tour simulator: a recipe (world, route, narration, sensors, seed) -> a tour.

``simulator.simulate`` is the entry point; ``ground_truth`` measures dead-reckoning drift.
The pieces: ``carmen_map`` (CARMEN .cmf/.tag files), ``world`` (wall grid and regions),
``ray_casting`` (the LIDAR), ``odometry_drift`` (wheel odometry), ``route`` (the walk).
"""
