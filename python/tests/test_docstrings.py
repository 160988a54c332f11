# LABELS: python unit
"""Every public function, class and method of the package has a docstring."""
import inspect

import twist


def test_every_public_name_is_documented():
    assert twist.__doc__
    missing = []
    for name in twist.__all__:
        obj = getattr(twist, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m, f in inspect.getmembers(obj):
                if m.startswith("_") or not callable(f) and not isinstance(f, property):
                    continue
                if not (getattr(f, "__doc__", "") or "").strip():
                    missing.append(name + "." + m)
    assert not missing, "no docstring: " + ", ".join(missing)
    assert {"read_sequence", "estimate", "radar_ego", "EventFrontEnd"} <= set(twist.__all__)
