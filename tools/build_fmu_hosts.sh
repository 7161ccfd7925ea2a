#!/usr/bin/env bash
# Build independent FMU hosts from their public sources and run them on flexbeam's FMUs:
#   * FMU Compliance Checker (modelica-tools/FMUComplianceChecker) over FMI Library 2.0.3
#     (modelon-community/fmi-library): FMI 1.0/2.0 only;
#   * OMSimulator (OpenModelica/OMSimulator with its 3rdParty submodule): FMI 2.0 and 3.0 CS;
#   * fmusim 0.0.39 (modelica/Reference-FMUs): FMI 2.0 and 3.0;  * PyFMI 2.5 (PYFMI=1).
# Not run by CI (here, on 2 cores: FMI Library ~1 min, OMSimulator ~5 min).
# Results are recorded in docs/fmu.md (Checked with),
# section "Checked with".
#
# Usage:  tools/build_fmu_hosts.sh [HOSTS_DIR]        (default /work/hosts)
#   SRC_CHECKER, SRC_FMIL, SRC_OMS, SRC_OMS3RD: git URLs or local clones/mirrors of the four
#   repositories (defaults: github.com).  Needs git, gcc/g++, make and a CMake 3.x (FMIL 2.0.3
#   does not configure with CMake 4: its merge_static_libs reads the LOCATION property), plus
#   libxml2 / ICU development headers for OMSimulator's xerces.
# Then:  RUN=1 tools/build_fmu_hosts.sh   also builds the example FMUs and runs both hosts
#        (into OUT, default /tmp/fmu_hosts); with PYFMI=1 too, also PyFMI 2.5 (pip, own venv).
set -euo pipefail

H=${1:-/work/hosts}
ROOT=$(cd "$(dirname "$0")/.." && pwd)   # the flexbeam checkout
CMAKE=${CMAKE:-/usr/bin/cmake}          # a CMake 3.x
JOBS=${JOBS:-2}
SRC_CHECKER=${SRC_CHECKER:-https://github.com/modelica-tools/FMUComplianceChecker.git}
SRC_FMIL=${SRC_FMIL:-https://github.com/modelon-community/fmi-library.git}
SRC_OMS=${SRC_OMS:-https://github.com/OpenModelica/OMSimulator.git}
SRC_OMS3RD=${SRC_OMS3RD:-https://github.com/OpenModelica/OMSimulator-3rdParty.git}
# The versions recorded in docs/fmu.md (Checked with).
CHECKER_COMMIT=c704b98           # master, 2023 (development discontinued upstream)
FMIL_TAG=2.0.3
OMS_COMMIT=b3cd4589              # v3.0.0-111, "Update 3rdParty (#1532)", 2025-11-03
OMS3RD_COMMIT=1168b8e255c1d57563a5f90ae31df2ba62f3c676   # the 3rdParty commit it pins

mkdir -p "$H"
cd "$H"

# ---------------------------------------------------------------- FMI Library + checker
[ -d fmi-library ] || git clone -q "$SRC_FMIL" fmi-library
git -C fmi-library checkout -q "$FMIL_TAG"
mkdir -p fmil-build
(cd fmil-build &&
 nice -n 10 "$CMAKE" ../fmi-library -DCMAKE_BUILD_TYPE=Release \
     -DFMILIB_INSTALL_PREFIX="$H/fmil-install" -DFMILIB_BUILD_TESTS=OFF \
     -DFMILIB_GENERATE_DOXYGEN_DOC=OFF -DFMILIB_BUILD_STATIC_LIB=ON -DFMILIB_BUILD_SHARED_LIB=ON &&
 nice -n 10 make -j"$JOBS" && make install)

[ -d FMUComplianceChecker ] || git clone -q "$SRC_CHECKER" FMUComplianceChecker
git -C FMUComplianceChecker checkout -q "$CHECKER_COMMIT"
# The checker's CMakeLists builds FMIL from a source folder of its own (ExternalProject); it is
# nine C files over FMIL's static library, so compile them directly against the install above.
mkdir -p FMUComplianceChecker/build
(cd FMUComplianceChecker/build &&
 printf '#define FMUCHK_VERSION "%s"\n#define FMIL_VERSION "%s"\n' \
     "$(git -C .. rev-parse --short HEAD)" "$FMIL_TAG" > fmu_checker_version.h &&
 nice -n 10 gcc -O2 -w -I. -I../include -I"$H/fmil-install/include" \
     ../src/Common/fmuChecker.c ../src/FMI1/*.c ../src/FMI2/*.c \
     "$H/fmil-install/lib/libfmilib.a" -ldl -lm -o fmuCheck.linux64)
CHK="$H/FMUComplianceChecker/build/fmuCheck.linux64"
"$CHK" -v | head -1

# ---------------------------------------------------------------- OMSimulator
if [ ! -d OMSimulator ]; then
    git clone -q "$SRC_OMS" OMSimulator
    git -C OMSimulator checkout -q "$OMS_COMMIT"
    rm -rf OMSimulator/3rdParty
    git clone -q "$SRC_OMS3RD" OMSimulator/3rdParty
    git -C OMSimulator/3rdParty checkout -q "$OMS3RD_COMMIT"
fi
(cd OMSimulator &&
 { [ -d .git ] || echo "v3.0.0.post111-gb3cd458" > version.txt; } &&   # no git: give the version
 nice -n 10 "$CMAKE" -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$H/OMSimulator/install" &&
 nice -n 10 "$CMAKE" --build build --target install -j"$JOBS")
OMS="$H/OMSimulator/install/bin/OMSimulator"
"$OMS" --version

# ---------------------------------------------------------------- fmusim (FMI 2.0 and 3.0)
# The FMI Reference FMUs' simulator, at the last commit holding it (modelica/Reference-FMUs
# c8d4e6d, fmusim 0.0.39; it has moved to a repository of its own since).  Compiled directly
# against the system's libxml2, zlib and CVODE (Debian: libxml2-dev zlib1g-dev libsundials-dev,
# SUNDIALS 6.4: SUN_COMM_NULL is SUNDIALS 7's NULL) with minizip from OMSimulator's 3rdParty zlib.
SRC_REFFMUS=${SRC_REFFMUS:-https://github.com/modelica/Reference-FMUs.git}
FMUSIM_COMMIT=c8d4e6d
if [ ! -d Reference-FMUs ]; then
    git clone -q "$SRC_REFFMUS" Reference-FMUs
    git -C Reference-FMUs checkout -q "$FMUSIM_COMMIT"
fi
MZ="$H/OMSimulator/3rdParty/zlib/contrib/minizip"
mkdir -p Reference-FMUs/build-fmusim
(cd Reference-FMUs/build-fmusim &&
 nice -n 10 gcc -O2 -w -std=gnu11 '-DFMUSIM_VERSION="0.0.39-c8d4e6d"' -DSUN_COMM_NULL=NULL \
     -I../fmusim -I../include -I/usr/include/libxml2 -I"$MZ" \
     ../src/FMI.c ../src/FMI1.c ../src/FMI2.c ../src/FMI3.c ../fmusim/*.c "$MZ/ioapi.c" "$MZ/unzip.c" \
     ../src/structured_variable_name.yy.c ../src/structured_variable_name.tab.c \
     -lxml2 -lz -lsundials_cvode -lsundials_nvecserial -ldl -lm -o fmusim)
FMUSIM="$H/Reference-FMUs/build-fmusim/fmusim"
"$FMUSIM" --version

# ---------------------------------------------------------------- run them (RUN=1)
[ "${RUN:-0}" = 1 ] || exit 0
OUT=${OUT:-/tmp/fmu_hosts}
mkdir -p "$OUT" "$OUT/tmp dir"
for case in "flying_wing fw" "hale_wing hale" "conventional conv"; do
    set -- $case
    for v in 2 3; do
        (cd "$ROOT" && PYTHONPATH="$ROOT" python -m flexbeam.cli fmu build "examples/$1.toml" \
             -o "$OUT/$2$v.fmu" --fmi-version $v)
    done
    # the checker: FMI 2.0 only; once plain, once unpacked under a path with a space
    "$CHK" -h 0.01 -s 5 -l 3 -o "$OUT/$2.chk.csv" -e "$OUT/$2.chk.log" "$OUT/${2}2.fmu"
    "$CHK" -h 0.01 -s 5 -l 3 -t "$OUT/tmp dir" -o "$OUT/$2.chks.csv" -e "$OUT/$2.chks.log" "$OUT/${2}2.fmu"
    grep -h -A2 "Checker reported" "$OUT/$2.chk.log" "$OUT/$2.chks.log"
    # OMSimulator: options before the FMU; run from the folder with a space
    for v in 2 3; do
        cp "$OUT/${2}$v.fmu" "$OUT/tmp dir/"
        (cd "$OUT/tmp dir" && "$OMS" --mode=cs --stopTime=5 --resultFile="${2}$v.oms.csv" "${2}$v.fmu" 2>&1 | tail -3)
    done
done
# several FMUs and instances in one system, inputs, FMU state, reset, outputs fed back
(cd "$OUT" && "$OMS" "$ROOT/tools/oms_check.lua")
# fmusim: 5 s plain; 2.5 s saving the serialised FMU state, then 2.5 s from it in a new process
for f in fw2 fw3 hale2 hale3 conv2 conv3; do
    (cd "$OUT/tmp dir" && cp "$OUT/$f.fmu" . &&
     "$FMUSIM" --interface-type cs --stop-time 5 --output-interval 0.01 --logging-on \
         --log-file "$f.fs.log" --output-file "$f.fs.csv" "$f.fmu" && echo "fmusim $f: OK" && cat "$f.fs.log")
done
for f in fw2 fw3; do
    (cd "$OUT/tmp dir" &&
     "$FMUSIM" --interface-type cs --stop-time 2.5 --output-interval 0.01 --logging-on --log-file "$f.a.log" \
         --final-fmu-state-file "$f.state" --output-file "$f.a.csv" "$f.fmu" &&
     "$FMUSIM" --interface-type cs --start-time 2.5 --stop-time 5 --output-interval 0.01 --logging-on \
         --log-file "$f.b.log" --initial-fmu-state-file "$f.state" --output-file "$f.b.csv" "$f.fmu" &&
     echo "fmusim $f via a state file: OK" && cat "$f.a.log" "$f.b.log" && tail -1 "$f.b.csv" | cut -c1-80 &&
     tail -1 "$f.fs.csv" | cut -c1-80)
done

# ---------------------------------------------------------------- PyFMI 2.5 (PYFMI=1)
# In its own virtual environment (PyFMI 2.5 needs NumPy < 2 and Cython < 3), compiled against
# the FMI Library above; tools/pyfmi_check.py works around its Python 3 bugs.
[ "${PYFMI:-0}" = 1 ] || exit 0
[ -x "$H/pyfmi-venv/bin/python" ] || python -m venv "$H/pyfmi-venv"
"$H/pyfmi-venv/bin/pip" install -q "numpy<2" "cython<3" scipy lxml setuptools wheel
FMIL_HOME="$H/fmil-install" nice -n 10 "$H/pyfmi-venv/bin/pip" install -q --no-deps --no-build-isolation pyfmi==2.5
mkdir -p "$OUT/py tmp"
(cd "$OUT" && PYFMI_TMP="$OUT/py tmp" LD_LIBRARY_PATH="$H/fmil-install/lib" \
     "$H/pyfmi-venv/bin/python" "$ROOT/tools/pyfmi_check.py" fw2.fmu conv2.fmu hale2.fmu)
