"""Signal processing: spectra, bands, levels, filter bank, peaks, standards (numpy/scipy)."""
