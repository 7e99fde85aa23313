# vsgrasp-spy: lcm-spy with the project's type jar (a shell script; it finds the
# jar relative to itself, so both copies are the same).
vsgrasp_script(vsgrasp-spy vsgrasp-spy)
