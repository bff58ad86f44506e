"""The C library under hostile inputs: ``tests/export/fuzz/emran_fuzz.c`` built with
AddressSanitizer and UndefinedBehaviorSanitizer (any error aborts), which asserts the
guarantees of ``emran.h`` after every call.

Law (each estimator kind): EMRAN_OK with a finite voltage within +-U_M and a finite kept
state, or an error code with the last good voltage and the controller and its learner bytewise
unchanged; a moderate sample is accepted after any history. Learner: a result >= 0 with a finite
state, or an error with the state bytewise unchanged.

The seeded driver (gcc or any C99 compiler) runs a fixed number of programs, so a verdict depends
on the code alone; libFuzzer (clang) explores from coverage for a bounded time.
"""

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from emran.export import build

pytestmark = pytest.mark.slow  # libFuzzer builds: the long tier

HARNESS = Path(__file__).parent / "fuzz" / "emran_fuzz.c"
SANITIZERS = ("-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")
# programs per target: about 20 s together under the sanitizers (a learner step with the filter
# costs ten times a law step without one)
PROGRAMS = {"none": 10000, "tde": 10000, "nn": 2500, "tde+nn": 2500, "learner": 2500}
LIBFUZZER_SECONDS = 6


def _compile(cc, out, *flags):
    src = build.source_dir()
    command = [cc, *build.C_FLAGS, *SANITIZERS, *flags, f"-I{src}", str(HARNESS),
               *(str(src / s) for s in build.SOURCES), "-o", str(out), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    assert done.returncode == 0, f"{' '.join(command)}\n{done.stderr}"
    return out


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    return _compile(build.find_compiler(), tmp_path_factory.mktemp("fuzz") / "emran_fuzz",
                    "-DEMRAN_FUZZ_MAIN")


@pytest.mark.parametrize("target", sorted(PROGRAMS))
def test_hostile_programs_keep_the_guarantees(driver, target):
    done = subprocess.run([str(driver), target, str(PROGRAMS[target]), "1"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr[-4000:]  # the harness names the broken guarantee
    report = json.loads(done.stdout)
    assert report["programs"] == PROGRAMS[target]
    # both answers were exercised, many times: accepted steps and refused ones
    assert report["ok"] > 10_000 and report["errors"] > 1000
    if target != "learner":
        assert report["probes"] > 1000  # moderate samples sent after hostile histories
        assert report["restarts"] > 10  # a history that overflowed the law was dropped
    if target in ("nn", "tde+nn"):
        # the learner refused pairs or the estimate was replaced, and the step went on
        assert report["faults"] > report["restarts"] + 100


def test_libfuzzer_finds_no_broken_guarantee(tmp_path):
    """Coverage-guided: clang's libFuzzer on the same target, bounded in time (CI installs
    clang; without it this fails, as the suite's other system tools do)."""
    clang = shutil.which("clang")
    assert clang, "clang is needed for libFuzzer (Debian: apt-get install -y clang)"
    fuzzer = _compile(clang, tmp_path / "emran_libfuzzer", "-fsanitize=fuzzer")
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    done = subprocess.run([str(fuzzer), f"-max_total_time={LIBFUZZER_SECONDS}", "-seed=1",
                           "-max_len=2048", "-print_final_stats=1", str(corpus)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-4000:]
    runs = [line for line in done.stderr.splitlines()
            if line.startswith("stat::number_of_executed_units")]
    assert runs and int(runs[0].split(":")[-1]) > 1000  # it ran, and on many inputs
