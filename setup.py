"""Stub for colcon's ament_python build, which still calls setup.py (colcon-core#208).

All metadata, dependencies and data files (ament index marker, package.xml,
config/*.yaml, the ``lib/rotor_hht/`` executables that ``ros2 run`` starts) live
in pyproject.toml. The one thing added here: data files carry the mode of the
source file into the wheel (and pip keeps it), so a checkout that lost the
executable bit would install ``lib/rotor_hht/*`` unrunnable; ``install_data``
below sets 0755 on them whatever the source mode.
"""
import os

from setuptools import setup

try:
    from setuptools.command.install_data import install_data as _install_data
except ImportError:  # setuptools < 64
    from distutils.command.install_data import install_data as _install_data


class install_data(_install_data):
    def run(self):
        super().run()
        for path in self.get_outputs():
            if os.path.basename(os.path.dirname(path)) == "rotor_hht" and \
                    os.path.basename(os.path.dirname(os.path.dirname(path))) == "lib":
                os.chmod(path, 0o755)


setup(cmdclass={"install_data": install_data})
