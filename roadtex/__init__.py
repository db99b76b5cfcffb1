"""roadtex: road texture measurements to simulation-ready roads, vehicle runs and friction.

The package layout mirrors the pipeline stages:

- :mod:`roadtex.campaign` -- the campaign manifest: the contract between instruments and processing;
- :mod:`roadtex.surface` -- road grids, OpenCRG/NPZ I/O, subsampling, PSD, ISO 8608, IRI;
- :mod:`roadtex.tables` -- summary tables;
- :mod:`roadtex.report` -- figures;
- :mod:`roadtex.validation` -- checks of processed results against what a generated campaign was built from (validation only);
- :mod:`roadtex.site` -- the virtual test site that *generates* campaigns. Processing never imports it.
"""

__version__ = "0.1.0"
