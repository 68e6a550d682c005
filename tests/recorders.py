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


def interrupt_at(t_stop):
    """A tracker that plays Ctrl-C in process: a KeyboardInterrupt once the run has passed
    ``t_stop`` (once)."""
    from vesiclekit.dynamics.trackers import Tracker

    class Interrupt(Tracker):
        priority = 90

        def __init__(self):
            self.done = False

        def handle(self, step, run):
            if step.t >= t_stop and not self.done:
                self.done = True
                raise KeyboardInterrupt
    return Interrupt()
