# The MuJoCo simulator arrives with issue 4.
