"""Scene data and every record the runtime returns are immutable: each dataclass of the renderers is frozen."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import renderers

MODULES = sorted(m.name.removeprefix("renderers.") for m in pkgutil.walk_packages(renderers.__path__, "renderers.")
                 if not m.ispkg)  # every stage's modules, the private ones too


def _dataclasses(module_name: str):
    module = importlib.import_module(f"renderers.{module_name}")
    return [c for _, c in inspect.getmembers(module, inspect.isclass)
            if dataclasses.is_dataclass(c) and c.__module__ == module.__name__]


def test_the_renderers_define_dataclasses_to_check():
    found = [c for m in MODULES for c in _dataclasses(m)]
    names = {f"{c.__module__}.{c.__qualname__}" for c in found}
    assert {"renderers.scene.model.Scene", "renderers.audit.census.Census", "renderers.formulas.expressions.CameraHit",
            "renderers.effects.analysis.EffectRecord", "renderers.predicates.exact.Surd"} <= names, sorted(names)


@pytest.mark.parametrize("module_name", MODULES)
def test_every_dataclass_of_the_renderers_is_frozen(module_name):
    thawed = [f"{c.__module__}.{c.__qualname__}" for c in _dataclasses(module_name) if not c.__dataclass_params__.frozen]
    assert not thawed, f"{thawed} can be changed after it is made; scene data and records are frozen"
