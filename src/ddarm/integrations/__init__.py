"""Adapters to other ecosystems, and exports for their tools: gymnasium
(:mod:`ddarm.integrations.gym`); a saved run as a rosbag2 or as a CSV or Parquet table
(:mod:`ddarm.integrations.export`, ``ddarm export``)."""
