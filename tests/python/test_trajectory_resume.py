"""A run stopped and resumed writes the same frame files as one that was
never stopped: no frame duplicated, none missing, byte for byte.

Two ways to stop: SIGTERM (the simulator checkpoints and exits 3), and a
crash (SIGKILL some time after a periodic checkpoint, with half a frame left
in the streamed files), after which --resume must cut every file back to
the length that the checkpoint recorded."""
import signal
import time


from conftest import FRAMES_CONFIG, FRAMES_EXPECTED, run_simulator

STREAMED = ("trajectory.xyz", "contacts.csv", "grains.pvd", "contacts.pvd")


def frames_in(partial):
    try:
        return (partial / "trajectory.xyz").read_bytes().count(b"Lattice=")
    except FileNotFoundError:
        return 0


def interrupt(out, sig, frames_before_stop):
    """Start the run, stop it with `sig` once `frames_before_stop` frames and a
    checkpoint are written; returns the exit status."""
    partial = out.parent / (out.name + ".partial")
    process = run_simulator(FRAMES_CONFIG, out, wait=False)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if frames_in(partial) >= frames_before_stop and (partial / "checkpoint.bin").exists():
            break
        time.sleep(0.005)
    assert process.poll() is None, "the run ended before it could be stopped"
    process.send_signal(sig)
    process.communicate(timeout=120)
    assert frames_in(partial) < FRAMES_EXPECTED
    return process.returncode, partial


def same_files(reference, resumed):
    names = sorted(p.relative_to(reference).as_posix() for p in reference.rglob("*")
                   if p.is_file() and p.name.endswith((".xyz", ".csv", ".pvd", ".vtp")))
    theirs = sorted(p.relative_to(resumed).as_posix() for p in resumed.rglob("*")
                    if p.is_file() and p.name.endswith((".xyz", ".csv", ".pvd", ".vtp")))
    assert names == theirs
    for name in names:
        assert (reference / name).read_bytes() == (resumed / name).read_bytes(), name


def test_stopped_run_continues_the_same_files(frames_run, tmp_path):
    out = tmp_path / "stopped"
    rc, partial = interrupt(out, signal.SIGTERM, 2)
    assert rc == 3
    resumed = run_simulator(FRAMES_CONFIG, out, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert frames_in(out) == FRAMES_EXPECTED
    same_files(frames_run, out)


def test_crashed_run_is_cut_back_to_its_checkpoint(frames_run, tmp_path):
    out = tmp_path / "crashed"
    rc, partial = interrupt(out, signal.SIGKILL, 3)
    assert rc == -signal.SIGKILL
    # as if killed in the middle of a frame
    with open(partial / "trajectory.xyz", "ab") as stream:
        stream.write(b"120\nLattice=\"1 0 0 0 1 0 0 0 1\" half a frame\nX 1 2")
    with open(partial / "contacts.csv", "ab") as stream:
        stream.write(b"99,1,2,0,0")
    (partial / "frames" / "grains_000099.vtp").write_text("stale")
    resumed = run_simulator(FRAMES_CONFIG, out, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert frames_in(out) == FRAMES_EXPECTED
    same_files(frames_run, out)
