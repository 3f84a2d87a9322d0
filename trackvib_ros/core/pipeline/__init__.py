"""The station pipeline: ingest, spectral, pass, twin and alert stages (numpy/scipy)."""
