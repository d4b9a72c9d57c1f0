#!/usr/bin/env python3
"""Reads an OpenFAST binary output (.outb) with third-party readers only, for
crates/fwt-sim/tests/outb_readers.rs (test-only: never used by the simulator).

    python3 outb_reference.py FILE.outb [READER ...]

READER: openfast_io (NREL's openfast-io: FAST_output_reader.FASTOutputFile) and/or pcrunch
(pCrunch.OpenFASTBinary); both by default. For each reader it prints

    reader <name>
    <channel names, tab-separated>
    <units, tab-separated>
    <one line per time step: the values, tab-separated, as Python's repr (round-trip exact)>

`data` is what the reader returns, without any conversion here.

Needs: python3 -m pip install openfast-io==5.0.0 pcrunch==2.1.5
"""
import sys


def dump(name, names, units, data):
    out = [f"reader {name}", "\t".join(names), "\t".join(units)]
    for row in data:
        out.append("\t".join(repr(float(x)) for x in row))
    sys.stdout.write("\n".join(out) + "\n")


def main():
    path = sys.argv[1]
    readers = sys.argv[2:] or ["openfast_io", "pcrunch"]
    for reader in readers:
        if reader == "openfast_io":
            from openfast_io.FAST_output_reader import FASTOutputFile

            f = FASTOutputFile(path)
            dump(reader, f.info["attribute_names"], f.info["attribute_units"], f.data)
        elif reader == "pcrunch":
            from pCrunch import OpenFASTBinary

            f = OpenFASTBinary(path)
            dump(reader, f.channels, f.units, f.data)
        else:
            sys.exit(f"unknown reader {reader}")


if __name__ == "__main__":
    main()
