"""Configuration of the spiking networks, with the paper's neuron parameters
(``docs/decisions.md``, Spiking neurons and Networks)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from sinrl.configs import check_choice, check_range, check_types, from_mapping

NEURON_TYPES = ("sd", "cuba")


@dataclass(frozen=True)
class NeuronParams:
    """One network's neuron parameters (lava-dl names); decays only for CUBA."""

    threshold: float
    tau_grad: float = 1.0
    scale_grad: float = 1.0
    current_decay: float = 0.0
    voltage_decay: float = 0.0

    def __post_init__(self) -> None:
        check_types(self, "snn_config.neuron")
        check_range("threshold", self.threshold, 0.0, 100.0, low_open=True)
        check_range("tau_grad", self.tau_grad, 0.0, 1000.0, low_open=True)
        check_range("scale_grad", self.scale_grad, 0.0, 1000.0, low_open=True)
        check_range("current_decay", self.current_decay, 0.0, 1.0)
        check_range("voltage_decay", self.voltage_decay, 0.0, 1.0)


PAPER_PARAMS = {
    "sd": {"sfe": NeuronParams(0.14, 0.82, 0.16), "san": NeuronParams(0.26, 0.44, 0.58)},
    "cuba": {"sfe": NeuronParams(0.31, 0.55, 2.34, 0.77, 0.49),
             "san": NeuronParams(0.93, 0.21, 3.47, 0.16, 0.78)},
}


@dataclass(frozen=True)
class SNNConfig:
    """The spiking feature extractor (SFE) and actor (SAN) of one neuron type.

    ``sfe``/``san`` default to the paper's parameters for ``neuron``; widths are PD.
    The CUBA actor's non-spiking readout uses the SAN's decays (PD). ``readout_exponent``:
    weight exponent of the actor's output layer (PD -3: weight steps of 1/256, so one
    quantization step moves the action mean by ~0.004 instead of ~0.03 and PPO's updates stay
    small against the narrow heading noise). ``fixed_point``: the SD hidden biases on the grid
    of Lava's fixed-point sigma state (steps of ``2^-18``), so that Lava's fixed-point
    simulation of the exported network reproduces the policy exactly (``docs/deploy.md``);
    off in policies saved before it existed.
    """

    neuron: str = "sd"
    sfe: NeuronParams | None = None
    san: NeuronParams | None = None
    sfe_layers: tuple[int, ...] = (128, 128)
    san_layers: tuple[int, ...] = (128, 128)
    action_dim: int = 2
    graded_spike: bool = False
    quantized: bool = True
    readout_exponent: int = -3
    fixed_point: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_types(self, "snn_config")
        check_choice("neuron", self.neuron, NEURON_TYPES)
        if self.sfe is None:
            object.__setattr__(self, "sfe", PAPER_PARAMS[self.neuron]["sfe"])
        if self.san is None:
            object.__setattr__(self, "san", PAPER_PARAMS[self.neuron]["san"])
        if not self.sfe_layers or not self.san_layers:
            raise ValueError("sfe_layers and san_layers need at least one layer each")
        if any(not 1 <= w <= 4096 for w in (*self.sfe_layers, *self.san_layers)) or len(
                self.sfe_layers) > 16 or len(self.san_layers) > 16:
            raise ValueError(f"snn_config layers: at most 16 layers of widths in [1, 4096], got "
                             f"{self.sfe_layers}, {self.san_layers}")
        if self.action_dim != 2:
            raise ValueError(f"snn_config.action_dim must be 2 (speed, turn: the env's "
                             f"action), got {self.action_dim}")
        check_range("snn_config.readout_exponent", self.readout_exponent, -8, 7)
        if self.extra:
            raise ValueError(f"snn_config.extra is reserved and must be empty, got "
                             f"{self.extra!r}")

    @property
    def delay(self) -> int:
        """Time bins the input needs to reach the actor's output (lava-dl CUBA delays)."""
        return len(self.sfe_layers) + len(self.san_layers) if self.neuron == "cuba" else 0

    @property
    def sfe_delay(self) -> int:
        """Time bins the input needs to reach the SFE's output."""
        return len(self.sfe_layers) if self.neuron == "cuba" else 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SNNConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "snn_config")
