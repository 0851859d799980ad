"""The paper's experiments built from the library: the GLOSA table (Table 4) and the demo."""
