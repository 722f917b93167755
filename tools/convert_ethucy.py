"""Convert the ETH/UCY pedestrian recordings (Social-GAN text format) into SINRL's track files.

Source: the ``datasets/raw/all_data`` files of a public copy of the Social-GAN data (the
project took them from github.com/abduallahmohamed/Social-STGCNN, MIT licence, which ships
them unchanged); see ``src/sinrl/data/ethucy/SOURCES.json`` for the commit, the files and
their SHA-256. The recordings themselves are the ETH (BIWI: Pellegrini et al., ICCV 2009)
and UCY (Lerner et al., Eurographics 2007) data sets, released for research.

    python tools/convert_ethucy.py SOURCE_DIR [--commit SHA] [--out src/sinrl/data/ethucy]

``SOURCE_DIR`` holds the ``.txt`` files (``frame ped x y`` per line, tab-separated, metres,
frames 10 apart = 0.4 s). Each scene becomes ``<scene>.npz`` in the format that
:func:`sinrl.sim.recorded.read_tracks` reads (``docs/recorded.md``): ``recording`` (int16),
``time`` (float32, seconds), ``ped`` (int32), ``xy`` (float32, ``(K, 2)``), one row per
annotated position, sorted by recording, pedestrian and time. The script writes nothing
but those files and ``SOURCES.json`` in ``--out``, and refuses to replace files it did not
write there.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from sinrl.files import sha256_of as sha256
from sinrl.sim.recorded import Scene, read_sgan, read_tracks

#: the five test scenes of the ETH/UCY benchmark and the recordings each is made of
SCENES = {
    "eth": ("biwi_eth.txt",),
    "hotel": ("biwi_hotel.txt",),
    "univ": ("students001.txt", "students003.txt"),
    "zara1": ("crowds_zara01.txt",),
    "zara2": ("crowds_zara02.txt",),
}
#: seconds per frame number (annotations every 10 frames = 0.4 s, 2.5 Hz)
SECONDS_PER_FRAME = 0.04
REPOSITORY = "github.com/abduallahmohamed/Social-STGCNN"
SOURCE_PATH = "datasets/raw/all_data"


def convert(rows_per_recording: list[np.ndarray]) -> dict[str, np.ndarray]:
    """The track file arrays of one scene from its recordings' ``frame ped x y`` rows."""
    parts = []
    for k, rows in enumerate(rows_per_recording):
        order = np.lexsort((rows[:, 0], rows[:, 1]))
        rows = rows[order]
        parts.append(np.column_stack([np.full(len(rows), k), rows]))
    data = np.concatenate(parts)
    return {"recording": data[:, 0].astype(np.int16),
            "time": (data[:, 1] * SECONDS_PER_FRAME).astype(np.float32),
            "ped": data[:, 2].astype(np.int32), "xy": data[:, 3:5].astype(np.float32)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("--commit", default="unknown")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "src/sinrl/data/ethucy")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    ours = {f"{s}.npz" for s in SCENES} | {"SOURCES.json"}
    strangers = sorted(p.name for p in args.out.iterdir() if p.name not in ours)
    if strangers:
        print(f"error: {args.out} holds files this script did not write: {strangers}",
              file=sys.stderr)
        return 2
    sources: dict[str, dict] = {}
    outputs: dict[str, str] = {}
    slots: dict[str, int] = {}
    for scene, files in SCENES.items():
        rows = []
        for name in files:
            path = args.source / name
            rows.append(read_sgan(path))
            sources[name] = {"sha256": sha256(path), "rows": int(len(rows[-1]))}
        target = args.out / f"{scene}.npz"
        with target.open("wb") as f:
            np.savez_compressed(f, **convert(rows))
        outputs[target.name] = sha256(target)
        slots[scene] = Scene(scene, read_tracks(target)).slots
    meta = {
        "what": "ETH/UCY pedestrian recordings, converted by tools/convert_ethucy.py",
        "source": {"repository": REPOSITORY, "commit": args.commit, "path": SOURCE_PATH,
                   "licence": "MIT (the repository); the recordings: ETH BIWI walking "
                              "pedestrians (Pellegrini et al. 2009) and UCY crowds (Lerner "
                              "et al. 2007), released for research use",
                   "files": sources},
        "scenes": {s: list(f) for s, f in SCENES.items()},
        "seconds_per_frame": SECONDS_PER_FRAME,
        "outputs": outputs,
        "slots": slots,
    }
    (args.out / "SOURCES.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {len(outputs)} scenes to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
