"""The decisions behind time limits of any length, without a cluster: the
warning's lead and when a task requeues itself (the real limit is tested on
the one-node Slurm in test_slurm_executor.py)."""
from pipeline.executors import slurm_task
from pipeline.executors.slurm_executor import warning_signal
from pipeline.run import attempt

STOPPED = attempt.EXIT_STOPPED_RESUMABLE


def test_the_warning_lead_follows_short_limits_and_is_capped_for_long_ones():
    assert warning_signal("24:00:00") == "TERM@120"
    assert warning_signal("00:30:00") == "TERM@120"
    assert warning_signal("00:04:00") == "TERM@60"
    assert warning_signal("00:01:00") == "TERM@15"
    assert warning_signal("00:00:20") == "TERM@10"
    assert warning_signal("2-00:00:00") == "TERM@120"


def test_a_warned_or_timed_out_task_requeues_and_a_cancelled_one_does_not():
    # the warning: only the job step was signalled, the job still runs
    assert slurm_task.should_requeue(STOPPED, False, "RUNNING", "None", 0)
    # the real limit: the batch script is signalled too, Slurm says why
    assert slurm_task.should_requeue(STOPPED, True, "COMPLETING", "TimeLimit", 0)
    # scancel: signalled, no time limit
    assert not slurm_task.should_requeue(STOPPED, True, "COMPLETING", "None", 0)
    assert not slurm_task.should_requeue(STOPPED, True, "RUNNING", "None", 0)
    # finished, failed, or requeued too often: no
    assert not slurm_task.should_requeue(0, False, "RUNNING", "None", 0)
    assert not slurm_task.should_requeue(1, True, "COMPLETING", "TimeLimit", 0)
    assert not slurm_task.should_requeue(STOPPED, False, "RUNNING", "None",
                                         slurm_task.MAX_REQUEUES)
