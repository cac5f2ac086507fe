"""Adapters to other ecosystems, and exports for their tools: gymnasium's learning tasks
(:mod:`ddarm.integrations.gym`, with its tasks, action spaces and registration beside it); a
saved run as a rosbag2 or as a CSV or Parquet table (:mod:`ddarm.integrations.export`,
``ddarm export``)."""
