"""The campaign: manifest, layout and validation (the contract between instruments and processing)."""
