"""The training loop of Garon et al. 2019 (§4.3) on the consolidated dataset.

Schedule: Adam β = (0.9, 0.999), ``lr`` for ``epochs`` epochs then ``lr_late`` for ``epochs_late``;
an epoch is one pass over the train split's probes. The domain-adaptation weight is
λ = 2/(1+exp(−8n/N)) − 1 with n the fractional epoch and N = ``epochs`` (the paper's 60 is the length
of its first phase). Without real images there is nothing to adapt to: the discriminator still
trains (its loss is logged) but the gradient reversal is set to 0, so it does not move the encoders.

A run directory holds ``config.json``, ``metrics.csv`` + ``metrics.jsonl`` (``metrics_log``) and
``checkpoints/last.pt``, written every ``checkpoint_every`` steps, at every epoch end and at the end.
``resume=True`` continues from it exactly (``checkpoint``), and only with the settings the run started
with: ``config.json`` is the run's resolved config, and a resumption whose settings differ (outside
``RESUMABLE_CHANGES``) is refused with the differing keys named (``RunConfigError``); callers that
do not hold the run's config read it with ``stored_run_config``. CPU by default, CUDA when present.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import torch
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from svlight.train.checkpoint import TrainState, last_checkpoint, load_checkpoint, save_checkpoint
from svlight.train.image_io import list_images
from svlight.train.inference import INPUT_KEYS
from svlight.train.batches import AugmentRanges, ProbeBatches, make_loader
from svlight.train.losses import DA_EPOCHS, total_loss
from svlight.train.metrics_log import MetricsLog
from svlight.train.model import IMAGE_HW, MASK_HW, PATCH_HW, SVLightNet

if TYPE_CHECKING:  # the config lives with the pipeline; this library only reads its fields
    from svlight.pipeline.config_schema import TrainConfig

CONFIG_NAME = "config.json"
# Settings that may change between a run and its resumption without changing its results.
RESUMABLE_CHANGES = {"max_steps", "loader_workers", "checkpoint_every", "val_max_batches", "threads"}


class RunConfigError(ValueError):
    """A run folder that cannot be resumed with the settings given; the message names the keys."""


def check_model_shapes(cfg: TrainConfig) -> None:
    """The network's input sizes are fixed (paper §4.1): refuse other values before anything starts."""
    fixed = {"image_size": (IMAGE_HW[1], IMAGE_HW[0]), "patch_size": PATCH_HW[0], "mask_size": MASK_HW}
    for key, want in fixed.items():
        have = getattr(cfg, key)
        if (tuple(have) if isinstance(want, tuple) else have) != want:
            raise ValueError(f"train.{key} = {have!r}: the network's input is fixed at {want!r}")


def stored_run_config(run_dir: str | Path) -> dict[str, Any] | None:
    """The resolved config a run started with (its ``config.json``), or None when there is none."""
    path = Path(run_dir) / CONFIG_NAME
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise RunConfigError(f"{path}: unreadable run config ({exc})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("train"), dict):
        raise RunConfigError(f"{path}: not a run config (no 'train' table)")
    return doc


def config_differences(before: dict[str, Any], cfg: TrainConfig) -> list[str]:
    """``train.KEY: old -> new`` for every setting outside ``RESUMABLE_CHANGES`` that differs."""
    now = json.loads(json.dumps(dataclasses.asdict(cfg)))  # tuples -> lists, as stored
    keys = sorted((set(now) | set(before)) - RESUMABLE_CHANGES)
    return [f"train.{k}: {before.get(k)!r} -> {now.get(k)!r}" for k in keys if before.get(k) != now.get(k)]


def resolve_device(device: str = "auto") -> torch.device:
    """``auto``: CUDA when available, else CPU."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def lr_at_epoch(epoch: int, cfg: TrainConfig) -> float:
    """``lr`` during the first ``epochs`` epochs, ``lr_late`` after."""
    return cfg.lr if epoch < cfg.epochs else cfg.lr_late


def planned_steps(cfg: TrainConfig, batches_per_epoch: int) -> int:
    """Steps of the full schedule, capped by ``max_steps`` when it is set."""
    full = (cfg.epochs + cfg.epochs_late) * batches_per_epoch
    return min(full, cfg.max_steps) if cfg.max_steps else full


def _to_device(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def validate(model: SVLightNet, dataset_path: str, cfg: TrainConfig, device: torch.device,
             n: float) -> dict[str, float] | None:
    """Mean loss terms over (up to ``val_max_batches``) un-augmented val batches; None without a val split."""
    batches = ProbeBatches(dataset_path, "val", cfg.batch_size, seed=cfg.seed, augment=AugmentRanges(enabled=False),
                           drop_last=False, shuffle=False, image_wh=cfg.image_size, patch=cfg.patch_size, mask_hw=cfg.mask_size)
    if batches.n_samples == 0:
        return None
    limit = cfg.val_max_batches or batches.batches_per_epoch
    sums: dict[str, float] = {}
    count = 0
    was_training = model.training
    model.eval()
    with torch.inference_mode():
        for k in range(min(limit, batches.batches_per_epoch)):
            batch = _to_device(batches.batch(0, k), device)
            out = model(*(batch[key] for key in INPUT_KEYS), 0.0)
            _, parts = total_loss(out, batch, n, _da_total(cfg))
            b = len(batch["image"])
            for key, v in parts.items():
                sums[key] = sums.get(key, 0.0) + float(v) * b
            count += b
    model.train(was_training)
    return {k: v / count for k, v in sums.items()}


def _optimizer_step(model: SVLightNet, optimizer: torch.optim.Optimizer, batch: dict[str, torch.Tensor], lr: float,
                    n: float, grl: float, da_total: float) -> dict[str, torch.Tensor]:
    """One Adam step on eq. 5 at fractional epoch ``n``; returns the detached loss terms."""
    for group in optimizer.param_groups:
        group["lr"] = lr
    out = model(*(batch[key] for key in INPUT_KEYS), grl)
    loss, parts = total_loss(out, batch, n, da_total)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()
    return parts


def _da_total(cfg: TrainConfig) -> float:
    return float(cfg.epochs) if cfg.epochs > 0 else DA_EPOCHS


def _run_config(cfg: TrainConfig, dataset_path: str, pretrained: str | None, real_dir: str | None,
                device: torch.device, n_real: int) -> dict[str, Any]:
    versions = {}
    for pkg in ("svlight", "torch", "numpy"):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return {"train": dataclasses.asdict(cfg), "dataset": str(dataset_path), "pretrained": pretrained,
            "real_dir": real_dir, "real_images": n_real, "device": str(device), "model": "SVLightNet",
            "versions": versions}


def _check_resumed_config(run_dir: Path, cfg: TrainConfig, real_dir: str | None) -> None:
    """Refuse to resume ``run_dir`` with settings other than those it started with."""
    stored = stored_run_config(run_dir)
    if stored is None:
        return
    diffs = config_differences(stored["train"], cfg)
    if (stored.get("real_dir") or None) != (real_dir or None):
        diffs.append(f"real_dir: {stored.get('real_dir')!r} -> {real_dir!r}")
    if diffs:
        raise RunConfigError(f"{run_dir}: cannot resume with settings that differ from the run's own "
                             f"({'; '.join(diffs)}); resume with the run's config ({run_dir / CONFIG_NAME}) "
                             f"or start a fresh run")


def _read_state_dict(path: str) -> dict[str, torch.Tensor]:
    """A torchvision densenet121 state dict from ``path``; ValueError naming the file when it is not one."""
    what = f"{path}: not a torchvision densenet121 state dict"
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as exc:  # the unpickler raises whatever a non-torch file makes it meet
        raise ValueError(f"{what} (not a torch file: {type(exc).__name__}: {exc})") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"{what} (a torch file holding a {type(state).__name__}, not a name -> tensor mapping)")
    return state


def build_model(pretrained: str | None, seed: int, log: Callable[[str], Any] = print) -> SVLightNet:
    """SVLightNet seeded with ``seed``; ``pretrained``: torchvision densenet121 weights for both trunks."""
    torch.manual_seed(seed)
    model = SVLightNet()
    if pretrained:
        try:
            reports = model.load_imagenet_trunks(_read_state_dict(pretrained))
        except KeyError as exc:  # the layers the trunks need are not in the file
            raise ValueError(f"{pretrained}: not a torchvision densenet121 state dict ({exc.args[0]})") from None
        loaded = ", ".join(f"{name} {len(r.loaded)} tensors ({len(r.ignored)} unused)"
                           for name, r in zip(("global", "local"), reports))
        log(f"loaded ImageNet DenseNet-121 weights from {pretrained} into both trunks: {loaded}")
    else:
        log("no --pretrained weights given: training the DenseNet trunks from scratch "
            "(the paper starts them from ImageNet)")
    return model


def train(dataset_path: str, run_dir: str, cfg: TrainConfig, *, pretrained: str | None = None,
          real_dir: str | None = None, resume: bool = True, device: str = "auto",
          log: Callable[[str], Any] = print) -> dict:
    """Train SVLightNet on ``dataset_path``'s train split into ``run_dir``; returns the final metrics."""
    run = Path(run_dir)
    check_model_shapes(cfg)
    ckpt = last_checkpoint(run)
    resuming = resume and ckpt.exists()
    if resuming:
        _check_resumed_config(run, cfg, real_dir)
    if cfg.batch_size < 2:
        raise ValueError("train.batch_size must be at least 2 (the network's batch norms need 2 samples)")
    real_images = list_images(real_dir) if real_dir else []
    if real_dir and not real_images:
        raise FileNotFoundError(f"{real_dir}: no EXR/HDR/PNG/JPG images found")
    dev = resolve_device(device)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    batches = ProbeBatches(dataset_path, "train", cfg.batch_size, seed=cfg.seed, real_images=real_images,
                           augment=AugmentRanges(tuple(cfg.exposure), tuple(cfg.gamma), cfg.hflip),
                           drop_last=True, image_wh=tuple(cfg.image_size), patch=cfg.patch_size,
                           mask_hw=tuple(cfg.mask_size))
    bpe = batches.batches_per_epoch
    if bpe == 0:
        raise ValueError(f"{dataset_path}: {batches.n_samples} train probes, fewer than one batch of {batches.n_syn}")

    # The weights (a checkpoint, ImageNet trunks) are loaded before anything is logged or written,
    # so a bad file ends the command with its one error.
    if resuming:
        torch.manual_seed(cfg.seed)
        model = SVLightNet()  # every weight comes from the checkpoint
    else:
        model = build_model(pretrained, cfg.seed, log)
    model.to(dev)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr, betas=tuple(cfg.betas))
    state = TrainState()
    if resuming:
        state, _ = load_checkpoint(ckpt, model, optimizer, map_location=dev)
    log(f"train split: {batches.n_samples} probes, {bpe} batches of {cfg.batch_size} per epoch "
        f"({batches.n_syn} synthetic + {batches.n_real} real); device {dev}")
    run.mkdir(parents=True, exist_ok=True)
    metrics = MetricsLog(run)
    if resuming:
        metrics.truncate_after(state.step)
        log(f"resumed from {ckpt} at step {state.step} (epoch {state.epoch}, batch {state.batch})")
    else:
        metrics.reset()
    (run / CONFIG_NAME).write_text(json.dumps(_run_config(cfg, dataset_path, pretrained, real_dir, dev,
                                                          len(real_images)), indent=1, sort_keys=True))

    total_steps = planned_steps(cfg, bpe)
    grl = 1.0 if real_images else 0.0
    last_parts: dict[str, float] = {}
    val: dict[str, float] | None = None
    val_step = -1
    extra = {"dataset": str(dataset_path)}
    log_every = max(1, total_steps // 20)
    model.train()
    progress = Progress(TextColumn("[bold]train"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("loss {task.fields[loss]}"), TimeRemainingColumn(),
                        console=Console(stderr=True))
    with progress:
        task = progress.add_task("train", total=total_steps, completed=state.step, loss="-")
        if state.step < total_steps:
            batches.set_epoch(state.epoch, state.batch, end_epoch=cfg.epochs + cfg.epochs_late)
            t_last = time.perf_counter()
            for batch in make_loader(batches, cfg.loader_workers):
                epoch, k = int(batch.pop("epoch")[0]), int(batch.pop("batch")[0])
                assert (epoch, k) == (state.epoch, state.batch), "loader and schedule out of step"
                lr, n = lr_at_epoch(epoch, cfg), epoch + k / bpe
                parts = _optimizer_step(model, optimizer, _to_device(batch, dev), lr, n, grl, _da_total(cfg))
                now = time.perf_counter()
                row = {"split": "train", "step": state.step + 1, "epoch": epoch, "batch": k, "epoch_fraction": n,
                       "lr": lr, **{key: float(v) for key, v in parts.items()},
                       "samples_per_s": len(batch["image"]) / max(now - t_last, 1e-9), "seconds": now - t_last}
                metrics.append(row)
                last_parts = {key: float(v) for key, v in parts.items()}
                state.step += 1
                state.batch += 1
                progress.update(task, completed=state.step, loss=f"{row['total']:.4f}")
                if state.step % log_every == 0:
                    log(f"step {state.step}/{total_steps} epoch {n:.2f} loss {row['total']:.4f} "
                        f"(i_sh {row['i_sh']:.4f}, d_sh {row['d_sh']:.4f}, lr {lr:g}, λ {row['da_lambda']:.3f})")
                if state.batch == bpe:  # the epoch is complete
                    state.epoch, state.batch = state.epoch + 1, 0
                    val = validate(model, dataset_path, cfg, dev, float(state.epoch))
                    val_step = state.step
                    if val is not None:
                        metrics.append({"split": "val", "step": state.step, "epoch": epoch, **val})
                        log(f"epoch {state.epoch} done: val loss {val['total']:.4f}")
                    save_checkpoint(ckpt, model, optimizer, state, extra)
                elif state.step % cfg.checkpoint_every == 0:
                    save_checkpoint(ckpt, model, optimizer, state, extra)
                if state.step >= total_steps:
                    break
                t_last = time.perf_counter()
    save_checkpoint(ckpt, model, optimizer, state, extra)
    if val_step != state.step:  # not already validated at this step (an epoch's end)
        val = validate(model, dataset_path, cfg, dev, state.epoch + state.batch / bpe)
    log(f"finished at step {state.step}: checkpoint {ckpt}" + (f", val loss {val['total']:.4f}" if val else ""))
    return {"steps": state.step, "epoch": state.epoch, "batch": state.batch, "train": last_parts, "val": val,
            "checkpoint": str(ckpt), "device": str(dev), "pretrained": bool(pretrained)}
