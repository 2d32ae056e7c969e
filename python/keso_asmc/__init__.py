"""The Python side of the KESO-ASMC FMUs (laid out like fmpy: one loader, one master, small CLIs).

- `keso_asmc.fmus`: the one FMU loader, variables addressed by name;
- `keso_asmc.cosim`: the one co-simulation master in the coupling order;
- `keso_asmc.paper`: the paper's Section IV (`python -m keso_asmc.paper`, behind ./scripts/run.sh);
- `keso_asmc.tuner`: the tuner on dask (`python -m keso_asmc.tuner`);
- `keso_asmc.docgen`: the generated blocks and phrases of the docs pages;
- `keso_asmc.testing`: the runs that the FMU tests and the golden fingerprints share.
"""

import pathlib

#: The repository root (the package is installed editable from its python/ folder): where dist/,
#: docs/ and fmus/ are.
ROOT = pathlib.Path(__file__).resolve().parents[2]
