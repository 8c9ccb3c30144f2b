"""check_section_model on every shipped model, and that it catches a broken one."""
import numpy as np
import pytest

from surrogate import check_section_model
from surrogate.baselines import BASELINES, Wang2004
from surrogate.contract import ContractError
from surrogate.registry import get_model
from surrogate.section import SectionForces


@pytest.mark.parametrize("name", [*sorted(BASELINES), "default", "wagner-ridge", "wagner-ridge-steady",
                                  "wagner-ridge-corot"])
def test_shipped_models_keep_the_contract(name):
    from surrogate.registry import MODELS_DIR

    passed = check_section_model(get_model(str(MODELS_DIR / name) if name == "wagner-ridge" else name))
    assert "check_mirror" in passed and "check_finite" in passed


class Lopsided(Wang2004):
    """Wang 2004 plus a normal force that does not flip with the mirror: breaks the plate's symmetry."""

    section_kernel = None

    def forces(self, state, memory=None):
        F = Wang2004().forces(state)
        return SectionForces(F_t=F.F_t, F_n=F.F_n + 1e-3 * state.speed ** 2, M=F.M)


class NotFinite(Wang2004):
    section_kernel = None

    def forces(self, state, memory=None):
        F = Wang2004().forces(state)
        return SectionForces(F_t=F.F_t / np.where(state.speed > 0, 1.0, 0.0), F_n=F.F_n, M=F.M)


def test_checker_catches_broken_symmetry_and_non_finite_output():
    with pytest.raises(ContractError, match="mirror"):
        check_section_model(Lopsided())
    with pytest.raises(ContractError, match="non-finite"):
        with np.errstate(divide="ignore", invalid="ignore"):
            check_section_model(NotFinite())
