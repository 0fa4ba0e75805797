"""Writing results: staged output directories, JSON, CSV and VTU files."""
