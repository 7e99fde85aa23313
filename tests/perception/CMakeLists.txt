# Perception tests arrive with issue 3.
