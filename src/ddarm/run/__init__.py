"""The run: the fixed-rate control loop over a built plant, sensors and law
(:mod:`ddarm.run.loop`), the references it follows (:mod:`ddarm.run.reference`), and what a
built simulation tells the models (its fourth-order parameters, its sampled-data loop)."""
