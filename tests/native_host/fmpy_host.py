"""The C host's loop (host.c) in fmpy, for Pythons that have fmpy and numpy but not this
project: the same configuration file, the same Gauss-Seidel order, the same rows.

usage: python fmpy_host.py CONFIG STEPS H OUTPUT
Only the configuration's fmu (its unzipped folder: two levels above BINARY), param,
initparam, connect and record lines are read; time is k h; the FMUs are freed in order. The
rows go to OUTPUT (a Python under wine writes terminal codes to its standard output).
"""

import sys
from pathlib import Path

from fmpy.fmi2 import FMU2Slave


def main(config: str, steps: str, step: str, output: str) -> None:
    fmus, names, links, records, params, init_params = [], {}, [], [], [], []
    for line in Path(config).read_text(encoding="utf-8").splitlines():
        keyword, *fields = line.split("\t")
        if keyword == "fmu":
            name, binary, _, guid = fields
            unzipped = Path(binary).parents[2]
            names[name] = len(fmus)
            fmus.append(FMU2Slave(guid=guid, unzipDirectory=str(unzipped), modelIdentifier=Path(binary).stem,
                                  instanceName=name))
        elif keyword in ("param", "initparam"):
            (params if keyword == "param" else init_params).append((names[fields[0]], int(fields[1]), float(fields[2])))
        elif keyword == "connect":
            links.append([names[fields[0]], int(fields[1]), names[fields[2]], int(fields[3]), 0.0])
        elif keyword == "record":
            records.append((names[fields[0]], int(fields[1])))
    h = float(step)
    rows = []

    def record(label):
        rows.append(label + "".join(f" {fmus[i].getReal([vr])[0]:.17g}" for i, vr in records))

    def exchange():
        for i, fmu in enumerate(fmus):
            for link in links:
                if link[2] == i and link[0] < i:
                    fmu.setReal([link[3]], [link[4]])
            for link in links:
                if link[0] == i:
                    link[4] = fmu.getReal([link[1]])[0]
        for link in links:
            if link[0] >= link[2]:
                fmus[link[2]].setReal([link[3]], [link[4]])

    for fmu in fmus:
        fmu.instantiate(loggingOn=True)
    for fmu in fmus:
        fmu.setupExperiment(startTime=0.0)
    for i, vr, value in params:
        fmus[i].setReal([vr], [value])
    for fmu in fmus:
        fmu.enterInitializationMode()
    for i, vr, value in init_params:
        fmus[i].setReal([vr], [value])
    exchange()
    record("init")
    for fmu in fmus:
        fmu.exitInitializationMode()
    for k in range(int(steps) + 1):
        t = k * h
        exchange()
        record(f"{t:.17g}")
        if k < int(steps):
            for fmu in fmus:
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for fmu in fmus:
        fmu.terminate()
        fmu.freeInstance()
    Path(output).write_text("\n".join(rows) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(*sys.argv[1:])
