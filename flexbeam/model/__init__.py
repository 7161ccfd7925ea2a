"""The aircraft description: dataclasses, reading and checking of aircraft files."""
