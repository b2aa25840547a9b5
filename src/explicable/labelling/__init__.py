"""The web labelling app: storage (SQLite), study logic, states and drawings, server."""
