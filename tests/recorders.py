"""Small helpers the tests share."""


def record_energy(model) -> list:
    """Wrap ``model.diagnostics`` so that every call appends the ``energy`` it reports to the
    returned list (the run loop calls it once per accepted step)."""
    seen = []
    plain = model.diagnostics

    def diagnostics(t, y):
        d = plain(t, y)
        seen.append(d["energy"])
        return d
    model.diagnostics = diagnostics
    return seen
