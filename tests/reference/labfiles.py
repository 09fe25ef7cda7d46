"""Files written the way lab software writes them (Vicon Nexus CSV, Excel, C3D).

The layouts follow the exporters' own output:

- Vicon Nexus "Export CSV": blocks ``Devices`` then ``Trajectories``, each with its
  title, its rate, a row of group labels written once over each group's first column
  (``Imported AMTI OR6 Series Force Plate #1 - Force``, ``Jumper:LASI``), the column
  names (``Frame,Sub Frame,Fx,Fy,Fz,...``), the units, and the samples (devices: one row
  per sub-frame, ``rate / trajectory rate`` of them per frame); a blank line ends a
  block. The plate reports the force the subject exerts on it in the lab frame (Z up),
  so Fz is negative under load. Missing marker samples are empty cells.
- Excel: a title row, a column-name row with units in parentheses, then numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PLATE = "Imported AMTI OR6 Series Force Plate #{k}"


def write_vicon_csv(
    path: Path,
    plates_fz_n: list[np.ndarray] | None,
    device_rate_hz: float,
    markers_mm: dict[str, np.ndarray] | None = None,
    marker_rate_hz: float = 100.0,
    subject: str = "Jumper",
) -> Path:
    """Write a Nexus CSV export: force plates (vertical force per plate, positive up
    as the body pushes down; written as Nexus does, negative) and markers ``(n, 3)``
    in mm, Z up (NaN written as empty cells)."""
    out: list[str] = []
    sub = round(device_rate_hz / marker_rate_hz) if plates_fz_n else 1
    if plates_fz_n:
        n = plates_fz_n[0].size
        groups, names, units = ["", ""], ["Frame", "Sub Frame"], ["", ""]
        for k in range(1, len(plates_fz_n) + 1):
            for part, cols, unit in (
                ("Force", ("Fx", "Fy", "Fz"), "N"),
                ("Moment", ("Mx", "My", "Mz"), "N.mm"),
                ("CoP", ("Cx", "Cy", "Cz"), "mm"),
            ):
                groups += [f"{PLATE.format(k=k)} - {part}", "", ""]
                names += list(cols)
                units += [unit] * 3
        out += ["Devices", f"{device_rate_hz:g}", ",".join(groups), ",".join(names)]
        out.append(",".join(units))
        for i in range(n):
            row = [str(i // sub + 1), str(i % sub)]
            for fz in plates_fz_n:
                f = float(fz[i])
                row += ["0.12", "-0.31", f"{-f:.6f}"]  # Fx, Fy, Fz (Nexus: negative load)
                row += ["10.5", "-3.2", "0"]  # moments
                row += ["201.3", "-150.2", "0"]  # centre of pressure
            out.append(",".join(row))
        out.append("")
    if markers_mm:
        m0 = next(iter(markers_mm.values()))
        groups, names, units = ["", ""], ["Frame", "Sub Frame"], ["", ""]
        for name in markers_mm:
            groups += [f"{subject}:{name}", "", ""]
            names += ["X", "Y", "Z"]
            units += ["mm"] * 3
        out += ["Trajectories", f"{marker_rate_hz:g}", ",".join(groups), ",".join(names)]
        out.append(",".join(units))
        for i in range(m0.shape[0]):
            row = [str(i + 1), ""]
            for xyz in markers_mm.values():
                row += ["" if not np.isfinite(v) else f"{v:.5f}" for v in xyz[i]]
            out.append(",".join(row))
        out.append("")
    path.write_text("\r\n".join(out) + "\r\n")  # Nexus writes Windows line ends
    return path


def write_force_xlsx(path: Path, fs_hz: float, plates_fz_n: list[np.ndarray]) -> Path:
    """An Excel sheet as a lab exports it: title, names with units, numbers."""
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Force"
    ws.append(["Trial CMJ 01 (exported from the plate software)"])
    ws.append(["Time (s)"] + [f"FP{k + 1} Fz (N)" for k in range(len(plates_fz_n))])
    for i in range(plates_fz_n[0].size):
        ws.append([i / fs_hz] + [float(f[i]) for f in plates_fz_n])
    wb.save(path)
    return path


def write_force_c3d(path: Path, fs_hz: float, plates_fz_n: list[np.ndarray]) -> Path:
    """A C3D file with the plates' calibrated analog channels ``Force.Fz1``, ... in N."""
    import ezc3d

    c = ezc3d.c3d()
    n = plates_fz_n[0].size
    ratio = 10
    c["parameters"]["POINT"]["RATE"]["value"] = [fs_hz / ratio]
    c["parameters"]["POINT"]["LABELS"]["value"] = ("sacrum",)
    c["data"]["points"] = np.ones((4, 1, n // ratio))
    labels = []
    for k in range(1, len(plates_fz_n) + 1):
        labels += [f"Force.Fx{k}", f"Force.Fz{k}"]
    c["parameters"]["ANALOG"]["RATE"]["value"] = [fs_hz]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = tuple(labels)
    c["parameters"]["ANALOG"]["UNITS"]["value"] = tuple(["N"] * len(labels))
    an = np.zeros((1, len(labels), (n // ratio) * ratio))
    for k, f in enumerate(plates_fz_n):
        an[0, 2 * k + 1] = f[: an.shape[2]]
    c["data"]["analogs"] = an
    c.write(str(path))
    return path
