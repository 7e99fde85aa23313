# Simulator tests arrive with issue 4.
