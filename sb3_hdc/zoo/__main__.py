"""``python -m sb3_hdc.zoo``: :func:`sb3_hdc.zoo.command.main`."""

from sb3_hdc.zoo.command import main

if __name__ == "__main__":  # not in the processes multiprocessing spawns, which import this module again
    main()
