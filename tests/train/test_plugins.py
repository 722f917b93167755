"""Third-party approaches arrive through the ``sinrl.approaches`` entry-point group."""

import importlib.metadata
import sys
import types

import pytest

from sinrl.cli import build_parser
from sinrl.plugins import PluginWarning
from sinrl.train import approaches
from sinrl.train.approaches import Approach, load_plugins, unregister


class FakeEntry:
    def __init__(self, name, value, target):
        self.name, self.value, self._target = name, value, target

    def load(self):
        if isinstance(self._target, Exception):
            raise self._target
        return self._target


def fake_entry_points(entries):
    def entry_points(group=None):
        return [e for e in entries] if group == approaches.PLUGIN_GROUP else []
    return entry_points


def test_a_plugin_registers_and_the_cli_offers_it(monkeypatch):
    module = types.ModuleType("my_plugin")

    def make():
        from sinrl.policies import GoalSeekingPolicy
        return Approach("plugin-robot", "a plug-in", "observation",
                        lambda spec: GoalSeekingPolicy())

    module.make = make
    monkeypatch.setitem(sys.modules, "my_plugin", module)
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        fake_entry_points([FakeEntry("plugin-robot", "my_plugin:make", make)]))
    try:
        assert load_plugins() == ["plugin-robot"]
        assert load_plugins() == []  # once per process
        assert "plugin-robot" in approaches.untrained()
        # the CLI builds its choices after the plug-ins load: the report accepts it
        args = build_parser().parse_args(["report", "runs", "--out", "x", "--baselines",
                                          "plugin-robot"])
        assert args.baselines == ["plugin-robot"]
        assert approaches.load_policy("plugin-robot").spec["algo"] == "plugin-robot"
    finally:
        unregister("plugin-robot")
        approaches._PLUGINS.discard("plugin-robot")


def test_a_broken_plugin_is_a_warning_naming_it_and_is_skipped(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "entry_points", fake_entry_points(
        [FakeEntry("broken", "nowhere:make", ImportError("no module named nowhere"))]))
    try:
        with pytest.warns(PluginWarning, match="plug-in 'broken' .* no module named nowhere"):
            assert load_plugins() == []
        assert load_plugins() == []  # tried once per process
    finally:
        approaches._PLUGINS.discard("broken")
