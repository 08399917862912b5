"""Stage `control_case2`: paper case 2 (the moving target of eq. 35, Table 6, Figs. 15-17).

See pipelines/control.py for what it reads and writes; conf/control_case2.yaml for the defaults.
"""
from pipelines._app import entry, launch
from pipelines.control import run

main = entry(run, "control_case2")


if __name__ == "__main__":
    launch(main, "control_case2")
