"""What ``integrator = "auto"`` means."""
from __future__ import annotations

from vesiclekit.dynamics.integrators.registry import REGISTRY
from vesiclekit.errors import check_choice

__all__ = ["AUTO_STIFF_MAX_UNKNOWNS", "choose_integrator"]

#: Up to this many unknowns ``"auto"`` chooses the stiff ``ros34`` (finite-difference
#: Jacobian) for a model without a preference.
AUTO_STIFF_MAX_UNKNOWNS = 1500


def choose_integrator(name: str, model=None, n_unknowns: int | None = None) -> str:
    """Resolve ``"auto"``: the model's ``preferred_integrator`` if it has one (the 3D
    model: ``ros34s``), else ``ros34`` up to :data:`AUTO_STIFF_MAX_UNKNOWNS` unknowns (the
    axisymmetric model; a finite-difference Jacobian costs ``n`` rhs and pays for itself
    many times over on a stiff membrane) and ``rk21`` beyond (the paper's RK2 with an
    adaptive step).  Any other name is checked and returned."""
    names = tuple(REGISTRY)
    if name != "auto":
        check_choice("integrator", name, names + ("auto",))
        return name
    pref = getattr(model, "preferred_integrator", None)
    if pref:
        return check_choice("preferred_integrator", pref, names)
    if n_unknowns is not None and n_unknowns > AUTO_STIFF_MAX_UNKNOWNS:
        return "rk21"
    return "ros34"
