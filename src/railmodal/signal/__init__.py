"""Signal processing: spectra, windows, filters, resampling and peak picking.

Pure functions on numpy arrays (samples in, arrays or result objects out); no file I/O.
"""
