"""What a fresh interpreter imports: a plain ``import vesiclekit`` and the command line's
``--help`` import no solver, no plotting, no dataframes, widgets or Dask; a run does not
import scipy.integrate; every public name still resolves to the object it names."""
import json
import os
import subprocess
import sys

import pytest

import vesiclekit

#: never imported by a plain ``import vesiclekit``
HEAVY = ("numba", "scipy", "scipy.integrate", "matplotlib", "pandas", "ipywidgets", "dask",
         "distributed")

_MODULES = "import json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))\n"


def modules_after(code: str, env=None) -> set:
    """The modules a fresh interpreter has loaded after running ``code``."""
    if env is None:
        env = {k: v for k, v in os.environ.items() if k != "VESICLEKIT_BLAS_THREADS"}
    env = dict(env, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", _MODULES.format(code=code)], env=env,
                         capture_output=True, text=True, check=True, timeout=120)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def test_a_plain_import_loads_nothing_heavy():
    loaded = modules_after("import vesiclekit")
    assert "vesiclekit" in loaded
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    assert "numpy" not in loaded


def test_the_command_line_help_imports_no_solver():
    code = ("import runpy\nsys.argv = ['vesiclekit', '--help']\n"
            "try:\n    runpy.run_module('vesiclekit', run_name='__main__')\n"
            "except SystemExit as exc:\n    assert exc.code == 0, exc.code\n")
    loaded = modules_after(code)
    assert "vesiclekit.cli" in loaded
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    solvers = {m for m in loaded if m.startswith(("vesiclekit.axi.", "vesiclekit.tri.",
                                                   "vesiclekit.dynamics.simulate"))}
    assert not solvers, sorted(solvers)


def test_a_run_does_not_import_scipy_integrate_or_plotting():
    code = ("import warnings; warnings.simplefilter('ignore')\n"
            "import vesiclekit\n"
            "s = vesiclekit.Scene.preset('paper-charged').replace(numerics={'t_end': 0.05})\n"
            "summary, _ = vesiclekit.simulate(s)\n"
            "assert summary['status'] == 'end_time' and summary['area_strain'] > 0, summary\n"
            "assert summary['energy'] > 0, summary\n")
    loaded = modules_after(code)
    assert "vesiclekit.axi.solver" in loaded        # the run did run the solver
    bad = loaded & {"scipy.integrate", "scipy.optimize", "matplotlib", "pandas",
                    "ipywidgets", "dask"}
    assert not bad, sorted(bad)


def test_in_a_jupyter_kernel_the_import_applies_the_blas_policy():
    # vesiclekit.config (which limits BLAS to one thread in a kernel) comes with the import
    loaded = modules_after("sys.modules['ipykernel'] = type(sys)('ipykernel')\n"
                           "import vesiclekit")
    assert "vesiclekit.config" in loaded
    loaded = modules_after("import vesiclekit", env=dict(os.environ,
                                                          VESICLEKIT_BLAS_THREADS="1"))
    assert "vesiclekit.config" in loaded


@pytest.mark.parametrize("name", vesiclekit.__all__)
def test_every_public_name_resolves_to_its_object(name):
    import importlib
    value = getattr(vesiclekit, name)
    if name == "__version__":
        assert isinstance(value, str)
        return
    module, attr = vesiclekit._LAZY[name]
    home = importlib.import_module(module)
    assert value is (home if attr is None else getattr(home, attr))
    assert name in dir(vesiclekit)


def test_the_public_api_as_before():
    from vesiclekit import ParameterError, simulate, validate, Scene, exact
    from vesiclekit.dynamics.simulate import simulate as simulate_itself
    assert simulate is simulate_itself and callable(validate) and callable(simulate)
    assert issubclass(ParameterError, ValueError)
    assert isinstance(Scene.preset("paper-charged"), Scene)
    assert exact.__name__ == "vesiclekit.exact"
    namespace = {}
    exec("from vesiclekit import *", namespace)
    assert set(vesiclekit.__all__) <= set(namespace)
    # a module of the package is an attribute too, as after eager imports
    assert vesiclekit.errors.ParameterError is ParameterError
    with pytest.raises(AttributeError):
        vesiclekit.no_such_name


def test_a_lazy_module_imports_on_first_attribute():
    import vesiclekit.errors
    from vesiclekit._lazy import lazy_module
    assert lazy_module("vesiclekit.errors") is sys.modules["vesiclekit.errors"]
    code = ("from vesiclekit._lazy import lazy_module\n"
            "w = lazy_module('vesiclekit.report.writer')\n"
            "assert 'vesiclekit.report.writer' not in sys.modules\n"
            "assert callable(w.read_csv)\n"
            "import vesiclekit.report.writer as real\n"
            "assert w.__doc__ == real.__doc__ and w.__dict__ is real.__dict__\n"
            "assert 'vesiclekit.report.writer' in sys.modules\n")
    assert "vesiclekit.report.writer" in modules_after(code)


def test_at_exit_the_objects_are_frozen_after_the_programs_own_handlers():
    # registered before vesiclekit.config, so it runs after config's handler (LIFO); the
    # program's own handler, registered after, runs before the freeze
    code = ("import atexit, gc\n"
            "atexit.register(lambda: print('last', gc.get_freeze_count() > 0, flush=True))\n"
            "import vesiclekit.config\n"
            "atexit.register(lambda: print('own', gc.get_freeze_count(), flush=True))\n"
            "assert gc.get_freeze_count() == 0\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    assert out.stdout.split() == ["own", "0", "last", "True"], out.stdout
