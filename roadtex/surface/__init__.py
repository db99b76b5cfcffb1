"""Road surfaces: grids, readers and writers, subsampling, spectra and ride indices."""
