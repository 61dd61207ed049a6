"""The report notebooks, installed with terra as ``terra.notebooks`` (see terra.resources)."""
