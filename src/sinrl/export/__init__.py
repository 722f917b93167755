"""Deploying the trained spiking path: lava-dl netx HDF5 files (Spiking-PPO-SD and -CUBA)
with a reference simulator, and NIR graphs (Spiking-PPO-CUBA); ``docs/deploy.md``."""

from sinrl.export.netx import NetxNetwork, export_netx, load_netx, run_netx
from sinrl.export.nir_graph import export_nir, run_nir, to_nir

__all__ = ["NetxNetwork", "export_netx", "export_nir", "load_netx", "run_netx",
           "run_nir", "to_nir"]
