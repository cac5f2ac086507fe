"""The bottom layer: what every other part uses and nothing of ddarm's own: names and units,
JSON safety, the search path for files, other tools' logs, and the table of moved modules."""
