"""The nbconvert report templates, installed with terra as ``terra.templates`` (see terra.resources)."""
