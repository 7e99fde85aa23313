# vsgrasp-plot is Python (matplotlib, Debian's python3 packages); bin/ gets a
# small wrapper that points it at the generated vsgrasp_lcm package.
vsgrasp_script(vsgrasp-plot vsgrasp-plot.in)
