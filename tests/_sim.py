"""Shared test helpers: a short simulated run of a paper case (reduced model), or the first revolutions of
its reference recording in bags/.

Every paper case is periodic at the preset (healthy, crack and crack_rub period 1, rub period 2), so it
gives the same orbit on any machine within a tolerance relative to the signal, and a test may simulate it
and assert on its decisions. :func:`recorded_arrays` gives the recorded samples, the same bits everywhere,
for tests that compare features to many digits."""
from pathlib import Path

BAGS = Path(__file__).resolve().parent.parent / "bags"


def simulate_arrays(case: str, revolutions: int = 16):
    """(arrays, fs) of ``revolutions`` revolutions of the paper case after the preset's warm-up."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    cfg = preset("paper", case).replace(**{"integration.model": "reduced"})
    r = run(cfg, revolutions=revolutions, model="reduced")
    return r.arrays(), r.sample_rate_hz


def recorded_arrays(case: str, revolutions: int = 16):
    """(arrays, fs) of the first ``revolutions`` revolutions (at most 48) of ``bags/paper_<case>.mcap``, with the
    names of :func:`simulate_arrays` (the vibration and ground-truth columns)."""
    from msgs_util.mcap_read import load_stream
    from msgs_util.topics import GROUND_TRUTH_TOPIC, resolve
    n = 360 * int(revolutions)
    vib = load_stream(BAGS / f"paper_{case}.mcap")
    truth = load_stream(BAGS / f"paper_{case}.mcap", resolve(GROUND_TRUTH_TOPIC))["data"]
    d = vib["data"]
    if d["time"].size < n:
        raise ValueError(f"revolutions = {revolutions} is invalid: the bag holds {d['time'].size // 360}")
    arrays = {"time_s": d["time"], "shaft_angle_deg": d["shaft_angle"], "lateral_y_m": d["lateral_y"],
              "lateral_z_m": d["lateral_z"], "torsional_rad": d["torsional"], "contact": truth["contact"],
              "crack_open_fraction": truth["crack_open_fraction"], "penetration_m": truth["penetration"],
              "normal_force_n": truth["normal_force"]}
    return {k: v[:n].copy() for k, v in arrays.items()}, vib["fs"]
