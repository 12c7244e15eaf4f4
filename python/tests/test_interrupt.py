"""A relaxation stops cleanly: on a Stop token, or on a signal, with the iterate reached kept."""

import os
import signal
import subprocess
import threading
import time

import pytest

import mwfoam


def unsettled_foam():
    """A jammed foam the paper's scheme does not settle (README): it runs until stopped."""
    return mwfoam.generate(200, 0.2, 0.14, seed=1, packed=True)


LONG = dict(scheme="paper", max_iterations=10**9)


def test_a_set_stop_returns_an_interrupted_result_and_the_foam_relaxes_on():
    foam = mwfoam.generate(100, 0.2, 0.2, seed=2)
    stop = mwfoam.Stop()
    stop.set()
    # Relaxed where it was generated (no overlaps to separate first): it stops at once.
    r = foam.relax(stop=stop)
    assert not r.converged and r.stop == "interrupted" and r.reason == "interrupted"
    assert r.iterations == 0
    again = foam.relax(phi=0.15, stop=mwfoam.Stop())
    assert again.converged, again.reason


def test_a_stop_set_from_another_thread_ends_a_long_relaxation():
    foam = unsettled_foam()
    stop = mwfoam.Stop()
    timer = threading.Timer(0.5, stop.set)
    timer.start()
    r = foam.relax(**LONG, stop=stop)
    timer.join()
    assert r.stop == "interrupted" and not r.converged
    assert r.iterations > 0
    assert foam.phi == pytest.approx(0.14, abs=1e-12)


def test_the_gil_is_released_while_relaxing():
    foam = unsettled_foam()
    stop = mwfoam.Stop()
    ticks = []
    worker = threading.Thread(target=lambda: ticks.append(foam.relax(**LONG, stop=stop)))
    worker.start()
    t0 = time.monotonic()
    counted = 0
    while time.monotonic() - t0 < 0.5:
        counted += 1  # Python runs here while the relaxation runs there
    stop.set()
    worker.join(timeout=30)
    assert not worker.is_alive()
    assert ticks[0].stop == "interrupted"
    assert counted > 1000


def kill_later(seconds, sig=signal.SIGINT):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), sig))
    timer.start()
    return timer


def test_ctrl_c_stops_the_relaxation_and_raises_with_the_result():
    foam = unsettled_foam()
    # Ends the test by itself (without KeyboardInterrupt) if the signal were not seen.
    stop = mwfoam.Stop(walltime=60)
    timer = kill_later(0.5)
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            foam.relax(**LONG, stop=stop)
    finally:
        timer.join()
    assert stop.cause == "stopped by SIGINT"  # Ctrl-C fired the token of the call
    r = caught.value.result
    assert r.stop == "interrupted" and not r.converged and r.iterations > 0
    # The foam holds that iterate, a state like any other.
    assert len(foam) == 200 and foam.phi == pytest.approx(0.14, abs=1e-12)
    assert foam.contacts["i"].size == r.n_contacts


def test_ctrl_c_stops_a_sweep_with_the_finished_steps(tmp_path):
    foam = unsettled_foam()
    timer = kill_later(0.5)
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            mwfoam.sweep(foam, tmp_path / "d", phi_from=0.14, phi_to=0.12, step=0.01, **LONG)
    finally:
        timer.join()
    assert all(len(v) == 0 for v in caught.value.table.values())
    settings = (tmp_path / "d" / "sweep.json").read_text()
    assert '"stopped": "stopped by SIGINT"' in settings


def test_a_signal_handler_that_sets_a_stop_returns_the_interrupted_result():
    foam = unsettled_foam()
    stop = mwfoam.Stop()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        timer = kill_later(0.5, signal.SIGTERM)
        r = foam.relax(**LONG, stop=stop)
        timer.join()
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert r.stop == "interrupted" and r.iterations > 0


PACKING = dict(n=2000, polydispersity=0.2, phi=0.14, seed=1, packed=True)


def test_a_packing_stopped_before_its_first_step_resumes_to_the_uninterrupted_one():
    stop = mwfoam.Stop()
    stop.set()
    with pytest.raises(InterruptedError, match="stopped by its observer after 0") as caught:
        mwfoam.generate(**PACKING, stop=stop)
    drawn = caught.value.foam
    assert caught.value.soft_disk_steps == 0
    whole = mwfoam.generate(**PACKING)
    assert drawn.radii.tolist() == whole.radii.tolist() and drawn.box == whole.box
    assert drawn.positions.tolist() != whole.positions.tolist()
    # From the drawn centres at rest, as an uninterrupted packing starts: the same bits.
    resumed = mwfoam.generate(**PACKING, resume=drawn)
    assert resumed.positions.tolist() == whole.positions.tolist()
    assert resumed.seed == whole.seed == 1


def test_a_packing_resumes_from_the_centres_the_cli_kept(tmp_path, cli):
    args = ["generate", "--n", 2000, "--polydispersity", 0.2, "--phi", 0.14, "--seed", 1,
            "--packed", "-o", "p.xyz"]
    with pytest.raises(subprocess.CalledProcessError) as stopped:
        cli(*args, "--max-walltime", "0", cwd=tmp_path)
    assert stopped.value.returncode == 124, stopped.value.stderr
    kept = mwfoam.read(tmp_path / "p.xyz")
    resumed = mwfoam.generate(**PACKING, resume=kept)
    cli(*args, cwd=tmp_path)
    by_cli = mwfoam.read(tmp_path / "p.xyz")
    assert resumed.positions.tolist() == by_cli.positions.tolist()
    assert resumed.positions.tolist() == mwfoam.generate(**PACKING).positions.tolist()


def test_a_packing_stopped_mid_way_keeps_the_centres_reached():
    settings = dict(PACKING, n=8000)
    # Stop's clock starts here: an 8000-disk packing takes thousands of steps, not 0.2 s.
    with pytest.raises(InterruptedError, match="stopped by its observer") as caught:
        mwfoam.generate(**settings, stop=mwfoam.Stop(walltime=0.2))
    reached, steps = caught.value.foam, caught.value.soft_disk_steps
    assert steps > 0
    with pytest.raises(InterruptedError) as at_once:
        mwfoam.generate(**settings, stop=mwfoam.Stop(walltime=0.0))
    drawn = at_once.value.foam
    assert at_once.value.soft_disk_steps == 0
    assert reached.radii.tolist() == drawn.radii.tolist() and reached.box == drawn.box
    assert reached.positions.tolist() != drawn.positions.tolist()
    # A resumed call starts from the centres it is given ...
    with pytest.raises(InterruptedError) as again:
        mwfoam.generate(**settings, resume=reached, stop=mwfoam.Stop(walltime=0.0))
    assert again.value.foam.positions.tolist() == reached.positions.tolist()
    # ... and minimises on from there.
    done = mwfoam.generate(**settings, resume=reached)
    assert done.radii.tolist() == drawn.radii.tolist() and done.box == drawn.box
    assert done.positions.tolist() != reached.positions.tolist()


def test_ctrl_c_stops_a_packing_and_raises_with_the_centres_reached():
    timer = kill_later(0.3)
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            mwfoam.generate(**dict(PACKING, n=8000))
    finally:
        timer.join()
    assert caught.value.soft_disk_steps > 0 and len(caught.value.foam) == 8000


def test_a_packing_resumes_only_from_its_own_disks():
    stop = mwfoam.Stop()
    stop.set()
    with pytest.raises(InterruptedError) as caught:
        mwfoam.generate(**PACKING, stop=stop)
    kept = caught.value.foam
    with pytest.raises(ValueError, match="has other radii than the settings draw"):
        mwfoam.generate(**dict(PACKING, seed=2), resume=kept)
    with pytest.raises(ValueError, match="has the box"):
        mwfoam.generate(**dict(PACKING, aspect=2.0), resume=kept)
    with pytest.raises(ValueError, match="give packed=True"):
        mwfoam.generate(**dict(PACKING, packed=False), resume=kept)
