"""The file ``spark-submit`` runs for ``freexo.spark``; ``python -m freexo.spark driver-path``
prints where the wheel installed it:

    spark-submit [OPTIONS] "$(python -m freexo.spark driver-path)" convert INPUT... -o OUT

spark-submit takes a file, and a package's module run as a file has no package
(``freexo/spark.py`` would fail on its relative imports). Python puts a script's own folder
first on ``sys.path``; this folder holds nothing else, so no ``freexo``, ``ray``, ``pyspark``
or ``pyarrow`` can be found there instead of the installed packages (docs/cluster.md).
"""
import sys

from freexo.spark import main

if __name__ == "__main__":
    sys.exit(main())
