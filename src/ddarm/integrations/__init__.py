"""Adapters to other ecosystems: gymnasium (:mod:`ddarm.integrations.gym`)."""
