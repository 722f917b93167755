import pytest
import torch

from sinrl.eval.energy import devices, energy_joules, energy_report
from sinrl.snn.counting import count_events

from ..snn.test_counting import two_layer_net


def test_the_papers_six_devices_come_first():
    d = devices()
    assert list(d)[:6] == ["cpu_x86", "cpu_arm", "gpu", "spinnaker", "spinnaker2", "loihi"]
    assert d["loihi"].synop == 2.71e-11 and d["loihi"].neuron == 8.1e-11
    assert {v.kind for v in d.values()} == {"conventional", "neuromorphic"}


def test_energy_of_the_hand_built_net_on_every_device():
    path, x = two_layer_net()
    counts = count_events(path, lambda: path[1][1](path[0][1](x)), torch.tensor([2]))
    report = energy_report(counts)
    # by hand: 13 neuromorphic / 22 conventional synops, 12 neuron updates
    expected_uj = {
        "cpu_x86": (22 * 8.6e-9 + 12 * 8.6e-9) * 1e6,
        "cpu_arm": (22 * 9.0e-10 + 12 * 9.0e-10) * 1e6,
        "gpu": (22 * 3.0e-10 + 12 * 3.0e-10) * 1e6,
        "spinnaker": (13 * 1.33e-8 + 12 * 2.60e-8) * 1e6,
        "spinnaker2": (13 * 4.5e-10 + 12 * 2.19e-9) * 1e6,
        "loihi": (13 * 2.71e-11 + 12 * 8.1e-11) * 1e6,
    }
    for name, value in expected_uj.items():
        assert report[name]["energy_uj_mean"] == pytest.approx(value, rel=1e-12)
        assert report[name]["energy_uj_std"] == 0.0
    assert report["loihi"]["synops_mean"] == 13 and report["gpu"]["synops_mean"] == 22


def test_energy_joules_picks_the_synops_by_device_kind():
    d = devices()
    assert energy_joules(10, 100, 1, d["loihi"]) == pytest.approx(10 * 2.71e-11 + 8.1e-11)
    assert energy_joules(10, 100, 1, d["gpu"]) == pytest.approx(101 * 3e-10)
