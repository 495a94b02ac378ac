"""Where the attempts of a batch run: subprocesses on this machine or Slurm
job arrays, and `status`, which reads the Slurm tasks' states.  Built on
``pipeline.run``."""
