"""Many runs: the job runner and its backends (local processes, Ray), parameter sweeps,
stability maps, robustness studies."""
