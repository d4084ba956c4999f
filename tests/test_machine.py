"""The hardware facts that run summaries and benchmark JSON record."""

from __future__ import annotations

import torch

from navrl.machine import cpu_model, describe_machine, machine_facts

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC 7551 32-Core Processor
flags\t\t: fpu sse avx avx2 fma

processor\t: 1
model name\t: AMD EPYC 7551 32-Core Processor
flags\t\t: fpu sse avx avx2 fma
"""


def test_cpu_model_reads_the_first_model_name(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    assert cpu_model(str(path)) == "AMD EPYC 7551 32-Core Processor"


def test_cpu_model_without_cpuinfo_falls_back_to_platform(tmp_path, monkeypatch):
    monkeypatch.setattr("platform.processor", lambda: "arm")
    assert cpu_model(str(tmp_path / "missing")) == "arm"
    monkeypatch.setattr("platform.processor", lambda: "")
    assert cpu_model(str(tmp_path / "missing")) == "unknown"


def test_machine_facts_name_the_cpu_its_isa_and_bf16(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    facts = machine_facts(str(path))
    assert facts["cpu"] == "AMD EPYC 7551 32-Core Processor"
    assert facts["native_bf16"] is False  # no avx512_bf16 / amx_bf16 flag
    assert facts["cpu_capability"] == torch.backends.cpu.get_cpu_capability()
    assert facts["torch_threads"] == torch.get_num_threads() and facts["cores"] >= 1
    bf16 = tmp_path / "cpuinfo_bf16"  # another file: the flag check is cached per path
    bf16.write_text(CPUINFO.replace("avx2 fma", "avx2 fma avx512f avx512_bf16"))
    assert machine_facts(str(bf16))["native_bf16"] is True


def test_describe_machine_is_one_line():
    facts = {"cpu": "AMD EPYC", "cpu_capability": "AVX2", "native_bf16": False}
    facts |= {"cores": 2, "torch_threads": 2}
    assert describe_machine(facts) == "AMD EPYC (AVX2, no native bf16), 2 cores, 2 torch threads"
    facts |= {"native_bf16": True, "cpu_capability": "AVX512"}
    assert describe_machine(facts) == "AMD EPYC (AVX512, native bf16), 2 cores, 2 torch threads"
