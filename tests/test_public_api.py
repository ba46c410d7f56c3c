"""The public API as a user meets it: every parameter documented, options keyword-only, unknown
keywords refused (after python-control's docstrings_test.py and kwargs_test.py)."""

from __future__ import annotations

import ast
import inspect
import itertools
import re
import textwrap
from collections.abc import Callable, Iterator

import numpy as np
import pytest

import fullcar


def _public() -> Iterator[tuple[str, Callable]]:
    """Every function and class of ``fullcar.__all__``, and the classes' public methods."""
    for name in fullcar.__all__:
        obj = getattr(fullcar, name)
        if inspect.isfunction(obj):
            yield name, obj
        elif (inspect.isclass(obj) and not getattr(obj, "_is_protocol", False)
              and not issubclass(obj, Exception)):
            yield name, obj
            for attr, member in vars(obj).items():
                if inspect.isfunction(member) and not attr.startswith("_"):
                    yield f"{name}.{attr}", member


PUBLIC = dict(_public())


def _attribute_docs(cls: type) -> str:
    """The string literals under a class's fields (``x: float`` then ``\"\"\"doc\"\"\"``), which
    inspect does not see: the house documents dataclass fields this way."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):
        return ""
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    out = []
    for field, after in itertools.pairwise(body):
        if (isinstance(field, ast.AnnAssign) and isinstance(field.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)):
            out.append(f"{field.target.id}: {after.value.value}")
    return "\n".join(out)


def _doc(obj: Callable) -> str:
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj):
        doc += "\n" + (inspect.getdoc(obj.__init__) or "") + "\n" + _attribute_docs(obj)
    return doc


def _parameters(obj: Callable) -> list[inspect.Parameter]:
    return [p for p in inspect.signature(obj).parameters.values() if p.name not in ("self",)]


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_every_public_parameter_is_documented(name):
    obj = PUBLIC[name]
    doc = _doc(obj)
    missing = [p.name for p in _parameters(obj)
               if not re.search(rf"(?<![\w.]){re.escape(p.name)}(?!\w)", doc)]
    assert not missing, f"{name}: parameters not named in its docstring: {missing}"


# Each function's data (what it computes on) stays positional; what follows is an option.
POSITIONAL = {"calibrate": 3, "compare": 3, "energy_table": 3, "estimate_pressures": 2,
              "frequency_response": 2,
              "highpass": 2, "modes": 2, "output_matrices": 3, "read_with_options": 2,
              "ride_comfort": 2, "signal_energy": 2, "spectrogram": 2, "state_space": 2,
              "sweep": 2, "tyre_stiffness": 2, "wk_weight": 2, "energy_delta_pct": 2}


@pytest.mark.parametrize("name", sorted(n for n, o in PUBLIC.items() if inspect.isfunction(o)
                                        and "." not in n))
def test_options_are_keyword_only(name):
    params = [p for p in _parameters(PUBLIC[name])
              if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    allowed = POSITIONAL.get(name, 1)
    assert len(params) <= allowed, (
        f"{name}: {[p.name for p in params[allowed:]]} may be passed by position; options "
        f"come after '*'")


@pytest.mark.parametrize("name", sorted(n for n, o in PUBLIC.items()
                                        if not any(p.kind is p.VAR_KEYWORD
                                                   for p in _parameters(o))))
def test_an_unknown_keyword_is_refused(name):
    obj = PUBLIC[name]
    if "." in name and not isinstance(inspect.getattr_static(
            getattr(fullcar, name.split(".")[0]), name.split(".")[1]), staticmethod):
        obj = getattr(_instance(name.split(".")[0]), name.split(".")[1])
    with pytest.raises(TypeError, match="unexpected keyword argument 'no_such_option'"):
        obj(no_such_option=1)


def _instance(cls_name: str) -> object:
    """One instance of a public class, for its bound methods."""
    cls = getattr(fullcar, cls_name)
    makers = {"MagicFormula": lambda: cls(), "MeasuredTable": lambda: cls((1.5, 2.3), (0.8, 1.0)),
              "Modes": lambda: fullcar.modes(fullcar.Vehicle(), [[2e5] * 4]),
              "FrequencyResponse": lambda: fullcar.frequency_response(fullcar.Scenario(), [1.0]),
              "Spectrogram": lambda: fullcar.spectrogram([0.0] * 1000, 1000.0),
              "Recording": lambda: fullcar.read_recording(b"t,a\n0,1\n0.01,2\n0.02,1\n" * 1),
              "Response": lambda: fullcar.simulate(fullcar.Scenario(), duration=0.5),
              "Detectability": lambda: fullcar.detectability(
                  fullcar.Scenario(), noise_rms=0.1, fs=200.0),
              "ReadOptions": lambda: fullcar.ReadOptions(),
              "Profile": lambda: cls([0.0, 1.0], [0.0, 0.01]),
              "Calibration": lambda: cls(fullcar.Vehicle(), {}, np.zeros((0, 0)), [], [],
                                         None)}
    return makers.get(cls_name, cls)()


@pytest.mark.parametrize("call", [
    lambda: fullcar.Scenario().with_(pressure_bar=2.0),
    lambda: fullcar.Vehicle().replace(spring_rate=1.0),
])
def test_keyword_collectors_refuse_unknown_names(call):
    with pytest.raises((TypeError, fullcar.FullCarInputError)):
        call()


def test_the_package_docstring_indexes_every_public_name():
    doc = fullcar.__doc__ or ""
    missing = [n for n in fullcar.__all__
               if n != "__version__" and not re.search(rf"(?<!\w){re.escape(n)}(?!\w)", doc)]
    assert not missing, f"fullcar's docstring index does not list: {missing}"
