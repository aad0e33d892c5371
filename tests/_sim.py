"""Shared test helper: a short simulated recording of a paper case (reduced model)."""


def simulate_arrays(case: str, revolutions: int = 16):
    """(arrays, fs) of ``revolutions`` revolutions of the paper case after the preset's warm-up."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    cfg = preset("paper", case).replace(**{"integration.model": "reduced"})
    r = run(cfg, revolutions=revolutions, model="reduced")
    return r.arrays(), r.sample_rate_hz
