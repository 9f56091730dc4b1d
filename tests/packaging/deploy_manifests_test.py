#!/usr/bin/env python3
"""packaging.deploy_manifests: deploy/compose.yaml and every document of
deploy/k8s/ agree with the Dockerfile and with the flags vantaged has.

    deploy_manifests_test.py REPO_ROOT VANTAGED VANTAGE

No container engine: the files are parsed (python3-yaml) and checked:
  - images: vantaged runs the image the Dockerfile's LABEL
    org.opencontainers.image.ref.name names (the tag `docker build -t` gives
    it); PostgreSQL is the official image pinned to a 15.x tag;
  - flags: every --flag in ENTRYPOINT + command/args, and every VANTAGE_*
    variable set, is one `vantaged --help` lists (read from the binary, so a
    manifest naming a flag this vantaged lacks fails);
  - ports: each container port is EXPOSEd and is the --listen or
    --health-listen port; probes hit a plaintext gRPC health port; Service
    target ports resolve;
  - volumes: --data-dir is the Dockerfile's VOLUME and is mounted; TLS files
    lie in a mounted Secret that has those keys; /tmp is writable when the
    root file system is read-only;
  - Pod Security "restricted" fields, resources, the Secret key references,
    PDB / Service / NetworkPolicy selectors against the Deployment labels,
    grace periods against --shutdown-grace-ms.
Then the same checks must reject mutated copies (wrong port, unknown flag,
privileged, ...): the test can fail.
"""

import copy
import posixpath
import re
import shlex
import subprocess
import sys
import urllib.parse
from pathlib import Path

import yaml


# --- inputs -----------------------------------------------------------------


def parse_dockerfile(path):
    """The runtime (last) stage: USER, uid, VOLUME, EXPOSE, ENTRYPOINT, CMD,
    HEALTHCHECK, ENV, LABELs."""
    text = Path(path).read_text()
    lines = []
    cur = ""
    for raw in text.splitlines():
        if raw.lstrip().startswith("#") and not cur:
            continue
        if raw.rstrip().endswith("\\"):
            cur += raw.rstrip()[:-1] + " "
            continue
        cur += raw
        if cur.strip():
            lines.append(cur.strip())
        cur = ""
    stages = []
    for line in lines:
        word, _, rest = line.partition(" ")
        word = word.upper()
        if word == "FROM":
            stages.append({"from": rest, "expose": [], "volume": [], "env": {},
                           "label": {}, "run": [], "copy": []})
            continue
        if not stages:
            continue
        st = stages[-1]
        if word == "EXPOSE":
            st["expose"] += [int(p.split("/")[0]) for p in rest.split()]
        elif word == "VOLUME":
            st["volume"] += (yaml.safe_load(rest) if rest.startswith("[")
                             else rest.split())
        elif word in ("ENTRYPOINT", "CMD"):
            st[word.lower()] = (yaml.safe_load(rest) if rest.startswith("[")
                                else ["/bin/sh", "-c", rest])
        elif word == "HEALTHCHECK":
            m = re.search(r"CMD\s+(\[.*\])", rest)
            st["healthcheck"] = yaml.safe_load(m.group(1)) if m else None
        elif word == "USER":
            st["user"] = rest.strip()
        elif word == "WORKDIR":
            st["workdir"] = rest.strip()
        elif word == "ENV":
            for k, v in re.findall(r'(\w+)=("[^"]*"|\S+)', rest):
                st["env"][k] = v.strip('"')
        elif word == "LABEL":
            for k, v in re.findall(r'([\w.\-]+)=("[^"]*"|\S+)', rest):
                st["label"][k] = v.strip('"')
        elif word == "RUN":
            st["run"].append(rest)
        elif word == "COPY":
            words = rest.split()
            flags = [w for w in words if w.startswith("--")]
            paths = [w for w in words if not w.startswith("--")]
            st["copy"].append({"flags": flags, "src": paths[:-1],
                               "dest": paths[-1] if paths else ""})
    rt = stages[-1]
    uid = None
    for r in rt["run"]:
        m = re.search(r"useradd\b.*?--uid\s+(\d+).*?\s(\S+)\s*(?:&&|$)", r)
        if m:
            users = re.findall(r"useradd\b[^&]*", r)
            for u in users:
                um = re.search(r"--uid\s+(\d+)", u)
                name = u.split()[-1]
                if um and name == rt.get("user"):
                    uid = int(um.group(1))
    rt["uid"] = uid
    return rt


def parse_help(text):
    """Long flags and environment variables a CLI11 --help lists, with the
    defaults it shows ([value])."""
    flags, defaults = set(), {}
    for line in text.splitlines():
        m = re.match(r"\s+(?:-\w,\s*)?(--[a-z0-9][a-z0-9-]*)(.*)", line)
        if m:
            flags.add(m.group(1))
            # CLI11 2.1 prints "--flag TYPE=default" ("[default]" in 2.2+).
            d = re.match(r"\s*[A-Z:]+(?:=(\S+)|\s+\[([^\]]*)\])", m.group(2))
            if d:
                defaults[m.group(1)] = d.group(1) or d.group(2)
    envs = set(re.findall(r"\b(VANTAGE_[A-Z0-9_]+)\b", text))
    return flags, defaults, envs


def installed_dashboard_rel(vantaged_help):
    """Where vantaged looks for the dashboard from its own directory, as its
    --help states it ("../share/vantage/dashboard")."""
    m = re.search(r"\((\.\./\S+) from this executable's directory\)",
                  vantaged_help)
    return m.group(1) if m else None


def run_help(binary):
    out = subprocess.run([binary, "--help"], capture_output=True, text=True,
                         timeout=30)
    if out.returncode != 0:
        raise SystemExit(f"{binary} --help failed: {out.stderr}")
    return out.stdout


def split_flags(args):
    """['--a', 'x', '--b=y', '--c'] -> [('--a', 'x'), ('--b', 'y'), ('--c', None)]"""
    out = []
    i = 0
    while i < len(args):
        a = str(args[i])
        if a.startswith("--"):
            if "=" in a:
                k, v = a.split("=", 1)
                out.append((k, v))
            elif i + 1 < len(args) and not str(args[i + 1]).startswith("--"):
                out.append((a, str(args[i + 1])))
                i += 1
            else:
                out.append((a, None))
        i += 1
    return out


def env_default(value):
    """Compose interpolation: '${X:-default}' -> 'default'."""
    return re.sub(r"\$\{\w+:?-([^}]*)\}", r"\1", str(value))


def port_of(hostport):
    return int(str(hostport).rsplit(":", 1)[1])


def duration_s(v):
    """Compose durations: '15s', '1m30s', '500ms'."""
    total = 0.0
    for n, unit in re.findall(r"([\d.]+)(ms|h|m|s|us)", str(v)):
        total += float(n) * {"h": 3600, "m": 60, "s": 1, "ms": 1e-3,
                             "us": 1e-6}[unit]
    return total


# --- checks -----------------------------------------------------------------


class Checker:
    def __init__(self, docker, vantaged_help, cli_help):
        self.d = docker
        self.flags, self.defaults, self.envs = parse_help(vantaged_help)
        self.cli_flags, _, self.cli_envs = parse_help(cli_help)
        self.errors = []
        self.image = docker["label"].get("org.opencontainers.image.ref.name")
        self.dashboard_rel = installed_dashboard_rel(vantaged_help)

    def err(self, where, msg):
        self.errors.append(f"{where}: {msg}")

    def check_dockerfile(self):
        d = self.d
        if not self.image:
            self.err("Dockerfile", "no LABEL org.opencontainers.image.ref.name")
        if not d.get("user") or d.get("user") in ("root", "0"):
            self.err("Dockerfile", "runtime stage runs as root (USER)")
        if d.get("uid") is None:
            self.err("Dockerfile", f"no useradd --uid for USER {d.get('user')}")
        ep = d.get("entrypoint", [])
        if not ep or Path(ep[0]).name != "vantaged":
            self.err("Dockerfile", f"ENTRYPOINT {ep} does not run vantaged")
        self.check_flags("Dockerfile ENTRYPOINT/CMD", ep[1:] + d.get("cmd", []))
        if not d.get("healthcheck") or "health" not in d["healthcheck"]:
            self.err("Dockerfile", "HEALTHCHECK is not `vantage ... health`")
        else:
            self.check_cli("Dockerfile HEALTHCHECK", d["healthcheck"])
        opts = dict(split_flags(ep[1:]))
        if opts.get("--data-dir") not in d["volume"]:
            self.err("Dockerfile", f"--data-dir {opts.get('--data-dir')} is "
                     f"not a VOLUME ({d['volume']})")
        if "--listen" in opts and port_of(opts["--listen"]) not in d["expose"]:
            self.err("Dockerfile", f"--listen {opts['--listen']} not EXPOSEd")
        self.check_dashboard_copy()
        for k in d["env"]:
            if k.startswith("VANTAGE_") and k not in self.envs | self.cli_envs:
                self.err("Dockerfile", f"ENV {k} is read by neither vantaged "
                         "nor vantage (--help)")

    def check_dashboard_copy(self):
        """The image puts the dashboard where its vantaged finds it without
        --http-static-dir: <vantaged's dir>/<rel from --help>."""
        w = "Dockerfile"
        if not self.dashboard_rel:
            self.err(w, "vantaged --help names no installed dashboard dir "
                     "(\"(../... from this executable's directory)\")")
            return
        bin_dir = next((c["dest"] for c in self.d["copy"]
                        if any(Path(x).name == "vantaged" for x in c["src"])),
                       None)
        if bin_dir is None:
            self.err(w, "no COPY of vantaged into the runtime stage")
            return
        want = posixpath.normpath(posixpath.join(bin_dir, self.dashboard_rel))
        dests = [posixpath.normpath(c["dest"]) for c in self.d["copy"]]
        if want not in dests:
            self.err(w, f"no COPY puts the dashboard at {want}, where "
                     f"vantaged in {bin_dir} looks for it (COPY "
                     f"destinations: {dests})")

    def check_flags(self, where, args):
        for k, _ in split_flags(args):
            if k not in self.flags:
                self.err(where, f"vantaged has no flag {k} (vantaged --help)")

    def check_cli(self, where, argv):
        if Path(str(argv[0])).name != "vantage":
            self.err(where, f"{argv[0]} is not the vantage CLI")
            return
        for k, _ in split_flags(argv[1:]):
            if k not in self.cli_flags:
                self.err(where, f"the vantage CLI has no flag {k}")
        if "health" not in argv:
            self.err(where, "does not run `vantage health`")

    def effective(self, command, args):
        """vantaged argv after a manifest's entrypoint/command and
        cmd/args overrides, as a dict of flags (last wins)."""
        ep = command if command is not None else self.d.get("entrypoint", [])
        cmd = args if args is not None else (
            [] if command is not None else self.d.get("cmd", []))
        return ep, list(ep[1:]) + list(cmd)

    def check_env(self, where, names):
        for n in names:
            if n.startswith("VANTAGE_") and n not in self.envs:
                self.err(where, f"vantaged reads no {n} (vantaged --help "
                         f"lists {sorted(self.envs)})")

    def grace_ms(self, opts):
        v = opts.get("--shutdown-grace-ms", self.defaults.get(
            "--shutdown-grace-ms", "0"))
        return int(v)

    # --- compose

    def check_compose(self, doc):
        w = "compose.yaml"
        services = doc.get("services", {})
        pg = {n: s for n, s in services.items()
              if str(s.get("image", "")).startswith("postgres")}
        vd = {n: s for n, s in services.items() if n not in pg}
        if len(pg) != 1:
            self.err(w, f"expected one postgres service, found {list(pg)}")
        if len(vd) < 2:
            self.err(w, f"expected 2 vantaged replicas, found {list(vd)}")
        pg_name, pg_svc = next(iter(pg.items())) if pg else (None, {})
        self.check_postgres(f"{w} {pg_name}", pg_svc.get("image", ""))
        pg_env = {k: env_default(v) for k, v in
                  (pg_svc.get("environment") or {}).items()}
        hc = (pg_svc.get("healthcheck") or {}).get("test", [])
        if "pg_isready" not in hc:
            self.err(f"{w} {pg_name}", "healthcheck does not run pg_isready")
        volumes = set((doc.get("volumes") or {}).keys())
        data_volumes = set()
        for name, s in vd.items():
            where = f"{w} {name}"
            if s.get("image") != self.image:
                self.err(where, f"image {s.get('image')} is not the "
                         f"Dockerfile's {self.image}")
            ctx = (s.get("build") or {}).get("context")
            if ctx is None or not (Path(self.compose_dir) / ctx /
                                   "Dockerfile").is_file():
                self.err(where, f"build context {ctx} holds no Dockerfile")
            cmd = s.get("command")
            ep = s.get("entrypoint")
            ep, argv = self.effective(ep, cmd)
            self.check_flags(where, argv)
            opts = dict(split_flags(argv))
            env = {k: env_default(v) for k, v in
                   (s.get("environment") or {}).items()}
            self.check_env(where, env)
            listen = port_of(opts.get("--listen", "x:0"))
            for p in s.get("ports", []):
                target = int(str(p).rsplit(":", 1)[1].split("/")[0])
                if target not in self.d["expose"]:
                    self.err(where, f"port {p}: {target} is not EXPOSEd "
                             f"({self.d['expose']})")
                if target != listen:
                    self.err(where, f"port {p}: vantaged listens on {listen}")
                host = str(p).split(":")
                if len(host) < 3 or host[0] not in ("127.0.0.1", "::1",
                                                    "localhost"):
                    if "--tls-cert" not in opts:
                        self.err(where, f"port {p} is published beyond "
                                 "loopback without TLS")
            if opts.get("--data-dir") not in self.d["volume"]:
                self.err(where, f"--data-dir {opts.get('--data-dir')} is not "
                         f"the Dockerfile's VOLUME {self.d['volume']}")
            mounts = {}
            for v in s.get("volumes", []):
                src, _, dst = str(v).partition(":")
                mounts[dst.split(":")[0]] = src
            src = mounts.get(opts.get("--data-dir"))
            if src is None:
                self.err(where, f"nothing is mounted at --data-dir "
                         f"{opts.get('--data-dir')}")
            elif src not in volumes:
                self.err(where, f"volume {src} is not a named volume")
            else:
                data_volumes.add(src)
            hcs = s.get("healthcheck") or {}
            test = hcs.get("test") or ["CMD"] + list(
                self.d.get("healthcheck") or [])
            if test[0] not in ("CMD", "CMD-SHELL"):
                self.err(where, f"healthcheck test {test}")
            argv_hc = test[1:] if test[0] == "CMD" else shlex.split(test[1])
            self.check_cli(f"{where} healthcheck", argv_hc)
            dep = (s.get("depends_on") or {})
            if not isinstance(dep, dict) or (dep.get(pg_name) or {}).get(
                    "condition") != "service_healthy":
                self.err(where, f"depends_on {pg_name} without condition "
                         "service_healthy")
            if s.get("restart") not in ("always", "unless-stopped",
                                        "on-failure"):
                self.err(where, f"restart policy {s.get('restart')}")
            grace = self.grace_ms(opts) / 1000
            stop = duration_s(s.get("stop_grace_period", "10s"))
            if not grace < stop <= grace + 30:
                self.err(where, f"stop_grace_period {stop} s does not fit "
                         f"--shutdown-grace-ms ({grace} s + a little)")
            url = env.get("VANTAGE_STORE") or opts.get("--store")
            if not url:
                self.err(where, "no --store / VANTAGE_STORE")
            else:
                u = urllib.parse.urlparse(url)
                if u.scheme not in ("postgresql", "postgres"):
                    self.err(where, f"store {url} is not PostgreSQL")
                if u.hostname != pg_name or (u.port or 5432) != 5432:
                    self.err(where, f"store host {u.hostname}:{u.port} is not "
                             f"the {pg_name} service")
                if u.username != pg_env.get("POSTGRES_USER") or u.path.strip(
                        "/") != pg_env.get("POSTGRES_DB"):
                    self.err(where, "store user/database differ from the "
                             "postgres service's POSTGRES_USER/POSTGRES_DB")
                if u.password != pg_env.get("POSTGRES_PASSWORD"):
                    self.err(where, "store password differs from "
                             "POSTGRES_PASSWORD")
        if len(data_volumes) != 1:
            self.err(w, f"the replicas do not share one data volume "
                     f"({sorted(data_volumes)})")

    def check_postgres(self, where, image):
        m = re.fullmatch(r"postgres:(\d+)(\.\d+)?(-[a-z0-9.]+)?", str(image))
        if not m or m.group(1) != "15" or not m.group(2):
            self.err(where, f"image {image} is not the official postgres "
                     "image pinned to a 15.x tag")

    # --- kubernetes

    def check_k8s(self, docs, kustomization):
        w = "k8s"
        by_kind = {}
        for d in docs:
            by_kind.setdefault(d.get("kind"), []).append(d)
        for kind in ("Deployment", "Service", "PodDisruptionBudget",
                     "NetworkPolicy", "PersistentVolumeClaim"):
            if kind not in by_kind:
                self.err(w, f"no {kind}")
        secrets = {}
        for s in by_kind.get("Secret", []):
            keys = set((s.get("data") or {}).keys()) | set(
                (s.get("stringData") or {}).keys())
            secrets[s["metadata"]["name"]] = keys
        pvcs = {p["metadata"]["name"]: p for p in
                by_kind.get("PersistentVolumeClaim", [])}
        for dep in by_kind.get("Deployment", []):
            self.check_deployment(dep, secrets, pvcs, by_kind)
        images = [i.get("name") for i in (kustomization.get("images") or [])]
        if self.image not in images:
            self.err("kustomization.yaml", f"images does not name "
                     f"{self.image}")

    def check_deployment(self, dep, secrets, pvcs, by_kind):
        name = dep["metadata"]["name"]
        w = f"Deployment {name}"
        spec = dep["spec"]
        if int(spec.get("replicas", 1)) < 2:
            self.err(w, "fewer than 2 replicas")
        labels = spec["template"]["metadata"].get("labels", {})
        sel = spec["selector"].get("matchLabels", {})
        if not sel or any(labels.get(k) != v for k, v in sel.items()):
            self.err(w, f"selector {sel} does not match labels {labels}")
        pod = spec["template"]["spec"]
        for f in ("hostNetwork", "hostPID", "hostIPC"):
            if pod.get(f):
                self.err(w, f"{f} is set")
        psc = pod.get("securityContext") or {}
        volumes = {v["name"]: v for v in pod.get("volumes", [])}
        for v in volumes.values():
            if "hostPath" in v:
                self.err(w, f"hostPath volume {v['name']}")
        containers = pod.get("containers", [])
        if not containers:
            self.err(w, "no containers")
        grace_pod = pod.get("terminationGracePeriodSeconds", 30)
        for c in containers + pod.get("initContainers", []):
            cw = f"{w} container {c['name']}"
            if c.get("image") != self.image:
                self.err(cw, f"image {c.get('image')} is not the "
                         f"Dockerfile's {self.image}")
            ep, argv = self.effective(c.get("command"), c.get("args"))
            self.check_flags(cw, argv)
            opts = dict(split_flags(argv))
            env = {e["name"]: e for e in c.get("env", [])}
            self.check_env(cw, env)
            for e in c.get("env", []):
                ref = (e.get("valueFrom") or {}).get("secretKeyRef")
                if ref and ref.get("key") not in secrets.get(ref.get("name"),
                                                              set()):
                    self.err(cw, f"env {e['name']}: Secret "
                             f"{ref.get('name')} has no key {ref.get('key')}")
            if "--store" not in opts and not (
                    env.get("VANTAGE_STORE", {}).get("valueFrom") or {}).get(
                        "secretKeyRef"):
                self.err(cw, "the store URL does not come from a Secret "
                         "(env VANTAGE_STORE via secretKeyRef)")
            # security context, container over pod
            sc = dict(psc)
            sc.update(c.get("securityContext") or {})
            if sc.get("runAsNonRoot") is not True:
                self.err(cw, "runAsNonRoot is not true")
            if sc.get("runAsUser") != self.d.get("uid"):
                self.err(cw, f"runAsUser {sc.get('runAsUser')} is not the "
                         f"Dockerfile user's uid {self.d.get('uid')}")
            if sc.get("privileged"):
                self.err(cw, "privileged")
            if sc.get("allowPrivilegeEscalation") is not False:
                self.err(cw, "allowPrivilegeEscalation is not false")
            if sc.get("readOnlyRootFilesystem") is not True:
                self.err(cw, "readOnlyRootFilesystem is not true")
            caps = sc.get("capabilities") or {}
            if "ALL" not in (caps.get("drop") or []):
                self.err(cw, "capabilities do not drop ALL")
            if set(caps.get("add") or []) - {"NET_BIND_SERVICE"}:
                self.err(cw, f"capabilities add {caps.get('add')}")
            if (sc.get("seccompProfile") or {}).get("type") not in (
                    "RuntimeDefault", "Localhost"):
                self.err(cw, "seccompProfile is not RuntimeDefault")
            res = c.get("resources") or {}
            for part, keys in (("requests", ("cpu", "memory")),
                               ("limits", ("memory",))):
                for k in keys:
                    if k not in (res.get(part) or {}):
                        self.err(cw, f"resources.{part}.{k} missing")
            # ports and probes
            ports = {}
            for p in c.get("ports", []):
                if "hostPort" in p:
                    self.err(cw, f"hostPort {p['hostPort']}")
                n = p["containerPort"]
                ports[p.get("name", str(n))] = n
                if n not in self.d["expose"]:
                    self.err(cw, f"containerPort {n} is not EXPOSEd "
                             f"({self.d['expose']})")
            listen = port_of(opts.get("--listen", "x:0"))
            health = (port_of(opts["--health-listen"])
                      if opts.get("--health-listen") else None)
            for n in ports.values():
                if n not in (listen, health):
                    self.err(cw, f"containerPort {n} is neither --listen "
                             f"({listen}) nor --health-listen ({health})")
            plain = health if health else (
                None if "--tls-cert" in opts else listen)
            for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
                pr = c.get(probe)
                if not pr:
                    self.err(cw, f"no {probe}")
                    continue
                g = pr.get("grpc")
                if not g:
                    self.err(cw, f"{probe} is not a gRPC probe")
                    continue
                port = ports.get(g["port"], g["port"])
                if port not in ports.values():
                    self.err(cw, f"{probe} port {g['port']} is no "
                             "containerPort")
                if port != plain:
                    self.err(cw, f"{probe} port {port} does not serve "
                             f"plaintext gRPC health (that is {plain}; "
                             "Kubernetes gRPC probes speak no TLS)")
                if g.get("service", ""):
                    self.err(cw, f"{probe} asks for service "
                             f"'{g['service']}': the health service knows "
                             "only ''")
            # mounts
            mounts = {m["mountPath"]: m for m in c.get("volumeMounts", [])}
            dd = opts.get("--data-dir")
            if dd not in self.d["volume"]:
                self.err(cw, f"--data-dir {dd} is not the Dockerfile's "
                         f"VOLUME {self.d['volume']}")
            m = mounts.get(dd)
            if not m:
                self.err(cw, f"nothing mounted at --data-dir {dd}")
            else:
                claim = (volumes.get(m["name"], {}).get(
                    "persistentVolumeClaim") or {}).get("claimName")
                pvc = pvcs.get(claim)
                if not pvc:
                    self.err(cw, f"--data-dir volume {m['name']} is no "
                             "PersistentVolumeClaim of these manifests")
                elif "ReadWriteMany" not in pvc["spec"].get("accessModes",
                                                             []):
                    self.err(cw, f"claim {claim} is not ReadWriteMany "
                             "(replicas share it)")
            if sc.get("readOnlyRootFilesystem"):
                t = mounts.get("/tmp")
                if not t or "emptyDir" not in volumes.get(t["name"], {}):
                    self.err(cw, "read-only root file system without an "
                             "emptyDir at /tmp")
            for flag in ("--tls-cert", "--tls-key", "--tls-client-ca",
                         "--tokens-file"):
                path = opts.get(flag)
                if not path:
                    continue
                mp = str(Path(path).parent)
                vm = mounts.get(mp)
                if not vm:
                    self.err(cw, f"{flag} {path}: nothing mounted at {mp}")
                    continue
                sec = (volumes.get(vm["name"], {}).get("secret") or {})
                if not sec:
                    self.err(cw, f"{flag} {path}: {mp} is not a Secret")
                elif Path(path).name not in secrets.get(sec.get("secretName"),
                                                        set()):
                    self.err(cw, f"{flag} {path}: Secret "
                             f"{sec.get('secretName')} has no key "
                             f"{Path(path).name}")
            grace = self.grace_ms(opts) / 1000
            if not grace < grace_pod <= grace + 60:
                self.err(cw, f"terminationGracePeriodSeconds {grace_pod} does "
                         f"not fit --shutdown-grace-ms ({grace} s)")
            self.check_selectors(w, labels, ports, listen, by_kind)

    def check_selectors(self, w, labels, ports, listen, by_kind):
        def matches(sel):
            return bool(sel) and all(labels.get(k) == v
                                     for k, v in sel.items())
        for svc in by_kind.get("Service", []):
            sw = f"Service {svc['metadata']['name']}"
            if not matches(svc["spec"].get("selector")):
                self.err(sw, f"selector does not match {w}'s labels")
            for p in svc["spec"].get("ports", []):
                t = p.get("targetPort", p.get("port"))
                t = ports.get(t, t)
                if t != listen:
                    self.err(sw, f"targetPort {p.get('targetPort')} is not "
                             f"the API port {listen}")
        for pdb in by_kind.get("PodDisruptionBudget", []):
            if not matches(pdb["spec"].get("selector", {}).get(
                    "matchLabels")):
                self.err(f"PDB {pdb['metadata']['name']}",
                         f"selector does not match {w}'s labels")
            if "minAvailable" not in pdb["spec"] and "maxUnavailable" not in \
                    pdb["spec"]:
                self.err(f"PDB {pdb['metadata']['name']}", "no budget")
        for np in by_kind.get("NetworkPolicy", []):
            nw = f"NetworkPolicy {np['metadata']['name']}"
            if not matches(np["spec"].get("podSelector", {}).get(
                    "matchLabels")):
                self.err(nw, f"podSelector does not match {w}'s labels")
            ing = [p.get("port") for r in np["spec"].get("ingress", [])
                   for p in r.get("ports", [])]
            if listen not in ing and not any(ports.get(p) == listen
                                             for p in ing):
                self.err(nw, f"ingress does not admit the API port {listen}")
            eg = [p.get("port") for r in np["spec"].get("egress", [])
                  for p in r.get("ports", [])]
            if 5432 not in eg:
                self.err(nw, "egress does not admit PostgreSQL (5432)")


def load_all(repo):
    compose = yaml.safe_load((repo / "deploy/compose.yaml").read_text())
    kdir = repo / "deploy/k8s"
    kust = yaml.safe_load((kdir / "kustomization.yaml").read_text())
    docs = []
    for res in kust.get("resources", []):
        docs += [d for d in yaml.safe_load_all((kdir / res).read_text()) if d]
    listed = {str(kdir / r) for r in kust.get("resources", [])}
    unlisted = [p.name for p in kdir.glob("*.yaml")
                if p.name != "kustomization.yaml" and str(p) not in listed]
    return compose, docs, kust, unlisted


def check(repo, docker, vhelp, chelp, compose, docs, kust):
    c = Checker(docker, vhelp, chelp)
    c.compose_dir = str(repo / "deploy")
    c.check_dockerfile()
    c.check_compose(compose)
    c.check_k8s(docs, kust)
    return c.errors


def mutations():
    """(description, function(compose, docs) mutating in place, expected
    substring of an error)."""
    def dep(docs):
        return next(d for d in docs if d["kind"] == "Deployment")

    def ctr(docs):
        return dep(docs)["spec"]["template"]["spec"]["containers"][0]

    def compose_svc(compose):
        return next(s for n, s in compose["services"].items()
                    if not str(s.get("image", "")).startswith("postgres"))

    return [
        ("k8s wrong containerPort",
         lambda c, d: ctr(d)["ports"][0].update(containerPort=50052),
         "not EXPOSEd"),
        ("k8s probe on the TLS port",
         lambda c, d: ctr(d)["readinessProbe"]["grpc"].update(port=50051),
         "does not serve plaintext"),
        ("k8s unknown flag",
         lambda c, d: ctr(d)["args"].append("--no-such-flag=1"),
         "no flag --no-such-flag"),
        ("compose unknown flag",
         lambda c, d: compose_svc(c).__setitem__(
             "command", list(compose_svc(c)["command"]) + ["--bogus"]),
         "no flag --bogus"),
        ("compose wrong port",
         lambda c, d: compose_svc(c).__setitem__("ports",
                                                 ["127.0.0.1:50051:50061"]),
         "not EXPOSEd"),
        ("privileged",
         lambda c, d: ctr(d)["securityContext"].update(privileged=True),
         "privileged"),
        ("privilege escalation",
         lambda c, d: ctr(d)["securityContext"].update(
             allowPrivilegeEscalation=True),
         "allowPrivilegeEscalation"),
        ("root user",
         lambda c, d: ctr(d)["securityContext"].update(runAsUser=0),
         "runAsUser 0"),
        ("no seccomp",
         lambda c, d: (ctr(d)["securityContext"].pop("seccompProfile"),
                       dep(d)["spec"]["template"]["spec"]["securityContext"]
                       .pop("seccompProfile")),
         "seccompProfile"),
        ("writable root fs",
         lambda c, d: ctr(d)["securityContext"].update(
             readOnlyRootFilesystem=False),
         "readOnlyRootFilesystem"),
        ("data dir elsewhere",
         lambda c, d: ctr(d)["volumeMounts"][0].update(mountPath="/data"),
         "nothing mounted at --data-dir"),
        ("PDB selector",
         lambda c, d: next(x for x in d if x["kind"] == "PodDisruptionBudget")
         ["spec"]["selector"].update(matchLabels={"app": "other"}),
         "PDB"),
        ("secret key",
         lambda c, d: ctr(d)["env"][0]["valueFrom"]["secretKeyRef"].update(
             key="password"),
         "has no key password"),
        ("no resources", lambda c, d: ctr(d).pop("resources"),
         "resources.requests.cpu"),
        ("other image", lambda c, d: ctr(d).update(image="vantage:latest"),
         "image vantage:latest"),
        ("postgres unpinned",
         lambda c, d: c["services"]["postgres"].update(image="postgres:latest"),
         "pinned"),
        ("compose no health dependency",
         lambda c, d: compose_svc(c).__setitem__("depends_on", ["postgres"]),
         "service_healthy"),
        ("compose short grace",
         lambda c, d: compose_svc(c).__setitem__("stop_grace_period", "2s"),
         "stop_grace_period"),
    ]


def docker_mutations():
    """Dockerfile (runtime stage) mutations the checks must reject."""
    def copy_of(d, name):
        return next(c for c in d["copy"]
                    if any(Path(x).name == name for x in c["src"])
                    or c["dest"].rstrip("/").endswith(name))

    return [
        ("dashboard elsewhere",
         lambda d: copy_of(d, "dashboard").update(
             dest="/usr/share/vantage/dashboard"),
         "no COPY puts the dashboard"),
        ("binaries elsewhere",
         lambda d: copy_of(d, "vantaged").update(dest="/usr/bin/"),
         "no COPY puts the dashboard"),
    ]


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    repo, vantaged, vantage = Path(sys.argv[1]), sys.argv[2], sys.argv[3]
    docker = parse_dockerfile(repo / "Dockerfile")
    vhelp, chelp = run_help(vantaged), run_help(vantage)
    compose, docs, kust, unlisted = load_all(repo)
    failed = False
    if unlisted:
        print(f"FAIL: deploy/k8s files not in kustomization.yaml: {unlisted}")
        failed = True
    errors = check(repo, docker, vhelp, chelp, compose, docs, kust)
    for e in errors:
        print(f"FAIL: {e}")
    failed |= bool(errors)
    n_docs = len(docs) + 1
    # Every mutation must be caught, with the expected complaint.
    def rejected(desc, expect, errs):
        new = [e for e in errs if e not in errors]
        if not any(expect in e for e in new):
            print(f"FAIL: mutation '{desc}' not rejected (expected an error "
                  f"with '{expect}', got {new})")
            return False
        print(f"ok: mutation '{desc}' rejected: "
              f"{next(e for e in new if expect in e)}")
        return True

    for desc, mutate, expect in mutations():
        c2, d2 = copy.deepcopy(compose), copy.deepcopy(docs)
        mutate(c2, d2)
        failed |= not rejected(desc, expect, check(repo, docker, vhelp, chelp,
                                                   c2, d2, kust))
    for desc, mutate, expect in docker_mutations():
        k2 = copy.deepcopy(docker)
        mutate(k2)
        failed |= not rejected(desc, expect, check(repo, k2, vhelp, chelp,
                                                   compose, docs, kust))
    if failed:
        print("deploy_manifests_test: FAILED")
        return 1
    print(f"deploy_manifests_test: passed: compose ({len(compose['services'])}"
          f" services) and {n_docs - 1} k8s documents agree with the "
          f"Dockerfile and vantaged --help; "
          f"{len(mutations()) + len(docker_mutations())} mutations rejected")
    return 0


if __name__ == "__main__":
    sys.exit(main())
