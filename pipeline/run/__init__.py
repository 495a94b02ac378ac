"""Running the simulations: profiles and run sets, the run cache, the batch
(runner, attempts, progress, signals, lock) and its cost.  Imports nothing
else of the pipeline; the executors implement ``run.executor.Executor``."""
