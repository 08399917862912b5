"""Stage `control_case2`: paper case 2 (the moving target of eq. 35, Table 6, Figs. 15-17).

See pipelines/control.py for what it reads and writes; conf/control_case2.yaml for the defaults.
"""
import hydra
from omegaconf import DictConfig

from pipelines._app import preflight, stage_main
from pipelines.control import run


@hydra.main(version_base=None, config_path="../conf", config_name="control_case2")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("control_case2")
    main()
