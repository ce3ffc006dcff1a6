"""scipy.spatial is imported only when a k-d tree is first built, not with the packages."""

from __future__ import annotations

import subprocess
import sys


def test_the_planners_import_without_scipy_spatial_until_a_tree_is_built() -> None:
    # `rollo plan` plans on the map view (distance transforms, A*) and builds no k-d tree: the
    # import of scipy.spatial (its k-d tree, Qhull and scipy.sparse) was about a twentieth of a
    # tiled course's `rollo plan`. The first tree still finds it.
    code = (
        "import sys, numpy as np\n"
        "import rollocli.mapping, rollocli.planning, rollocli.autonomy\n"
        "before = 'scipy.spatial' in sys.modules\n"
        "from rollocli.planning import ObstaclePoints\n"
        "tree = ObstaclePoints.build(np.array([[1.0, 2.0, 0.5], [3.0, 1.0, 0.2]])).tree\n"
        "print(before, 'scipy.spatial' in sys.modules, tree.query([1.0, 2.0, 0.5])[0])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.split() == ["False", "True", "0.0"]
