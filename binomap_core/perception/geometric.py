"""The ``geometric`` backend: RANSAC table-plane removal, then DBSCAN clusters (open3d), with the query
resolved by category-agnostic rules: ``nearest`` (to the cameras), ``largest``, ``near`` (to the
request's anchor points, e.g. the hands touching the object) or ``region:NAME``."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from binomap_core.errors import ConfigError, PerceptionError
from binomap_core.geometry.cloud import MIN_POINTS
from binomap_core.perception.base import (
    PerceptionBackend,
    PerceptionRequest,
    PerceptionResult,
    cloud_from_masks,
)
from binomap_core.sensing import back_project

RULES = ("nearest", "largest", "near", "region:NAME")


@dataclass(frozen=True)
class Cluster:
    """One DBSCAN cluster: indices into the fused cloud and its points (N,3) [m]."""

    indices: np.ndarray
    points: np.ndarray


class GeometricBackend(PerceptionBackend):
    """Category-agnostic segmentation of objects standing on a table.

    Args:
        plane_threshold_m: RANSAC inlier distance of the table plane [m]; points within twice this
            above the plane, or below it, are dropped.
        voxel_m: voxel size of the cloud clustered by DBSCAN [m].
        eps_m: DBSCAN neighbourhood radius [m].
        min_cluster_points: smallest cluster kept, in voxels [-].
        seed: seed of the RANSAC sampling [-].
        join_m: clusters that border the same occluded region of a view (a hand lying across an
            object cuts it apart) and come within this distance of each other are joined [m].
    """

    name = "geometric"

    def __init__(
        self,
        plane_threshold_m: float = 0.003,
        voxel_m: float = 0.004,
        eps_m: float = 0.012,
        min_cluster_points: int = 20,
        seed: int = 0,
        join_m: float = 0.15,
    ) -> None:
        if min(plane_threshold_m, voxel_m, eps_m) <= 0.0 or min_cluster_points < 1 or join_m < 0.0:
            raise ConfigError(
                "thresholds, voxel size and eps must be positive, min_cluster_points >= 1, join_m >= 0"
            )
        self.plane_threshold_m = plane_threshold_m
        self.voxel_m = voxel_m
        self.eps_m = eps_m
        self.min_cluster_points = min_cluster_points
        self.seed = seed
        self.join_m = join_m

    def clusters(self, points: np.ndarray, query: str) -> list[Cluster]:
        """Remove the dominant plane (the table) and cluster what stands above it."""
        import open3d as o3d

        if len(points) < 3 * MIN_POINTS:
            raise PerceptionError(f"query '{query}' (geometric): only {len(points)} points with valid depth")
        o3d.utility.random.seed(self.seed)
        down = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)).voxel_down_sample(self.voxel_m)
        if len(down.points) < 3 * MIN_POINTS:
            raise PerceptionError(
                f"query '{query}' (geometric): the scene cloud is too small to find a table"
            )
        plane, _ = down.segment_plane(self.plane_threshold_m, 3, 500)
        normal, offset = np.asarray(plane[:3]), float(plane[3])
        if normal[2] < 0.0:
            normal, offset = -normal, -offset
        height = points @ normal + offset
        keep = np.flatnonzero(height > 2.0 * self.plane_threshold_m)
        if len(keep) < MIN_POINTS:
            raise PerceptionError(f"query '{query}' (geometric): nothing stands on the table plane")
        above = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[keep])).voxel_down_sample(
            self.voxel_m
        )
        centres = np.asarray(above.points)
        labels = np.asarray(above.cluster_dbscan(self.eps_m, 3))
        dist, nearest = cKDTree(centres).query(points[keep], distance_upper_bound=self.voxel_m)
        point_labels = np.where(np.isfinite(dist), labels[np.minimum(nearest, len(labels) - 1)], -1)
        out = []
        for lab in np.unique(labels[labels >= 0]):
            if int((labels == lab).sum()) >= self.min_cluster_points:
                idx = keep[point_labels == lab]
                out.append(Cluster(idx, points[idx]))
        if not out:
            raise PerceptionError(f"query '{query}' (geometric): no object cluster above the table")
        return out

    def join_occluded(
        self, clusters: list[Cluster], request: PerceptionRequest, owner: np.ndarray, pixels: np.ndarray
    ) -> list[Cluster]:
        """Join the clusters that border one connected occluded region of a view and come within
        ``join_m`` of each other (``owner``: each point's view, ``pixels``: its (row, column))."""
        import cv2

        if not request.occluded or len(clusters) < 2:
            return clusters
        parent = list(range(len(clusters)))

        def root(i: int) -> int:
            while parent[i] != i:
                i = parent[i]
            return i

        trees = [cKDTree(c.points) for c in clusters]
        for view, occluded in enumerate(request.occluded):
            labels = np.full(np.shape(occluded), -1, dtype=np.int64)
            for k, c in enumerate(clusters):
                mine = c.indices[owner[c.indices] == view]
                labels[pixels[mine, 0], pixels[mine, 1]] = k
            count, regions = cv2.connectedComponents(np.asarray(occluded, dtype=np.uint8))
            rim = cv2.dilate(regions.astype(np.float32), np.ones((5, 5), np.uint8)).astype(np.int64)
            for region in range(1, count):
                touching = np.unique(labels[(rim == region) & (labels >= 0)])
                for a, b in itertools.pairwise(touching):
                    near, _ = trees[a].query(clusters[b].points, distance_upper_bound=self.join_m)
                    if np.isfinite(near).any():
                        parent[root(int(b))] = root(int(a))
        groups: dict[int, list[int]] = {}
        for k in range(len(clusters)):
            groups.setdefault(root(k), []).append(k)
        out = []
        for members in groups.values():
            idx = np.concatenate([clusters[k].indices for k in members])
            out.append(Cluster(idx, np.vstack([clusters[k].points for k in members])))
        return out

    def select(self, clusters: list[Cluster], request: PerceptionRequest) -> Cluster:
        """Apply the query's rule to the clusters."""
        q = request.query.strip()
        if q == "largest":
            return max(clusters, key=lambda c: len(c.indices))
        if q == "nearest":
            eye = np.mean([f.camera.extrinsics.eye for f in request.frames], axis=0)
            return min(clusters, key=lambda c: float(np.linalg.norm(c.points - eye, axis=1).min()))
        if q == "near":
            if request.anchors is None or len(request.anchors) == 0:
                raise PerceptionError(f"query '{q}' (geometric): the request has no anchor points")
            anchors = np.asarray(request.anchors, dtype=np.float64).reshape(-1, 3)
            return min(clusters, key=lambda c: float(np.mean(cKDTree(c.points).query(anchors)[0])))
        if q.startswith("region:"):
            name = q.removeprefix("region:")
            if name not in request.regions:
                known = ", ".join(sorted(request.regions)) or "none"
                raise PerceptionError(f"query '{q}' (geometric): unknown region '{name}' (regions: {known})")
            region = request.regions[name]
            counts = [int(region.contains(c.points).sum()) for c in clusters]
            if max(counts) == 0:
                raise PerceptionError(f"query '{q}' (geometric): no object in region '{name}'")
            return clusters[int(np.argmax(counts))]
        raise PerceptionError(f"query '{q}' (geometric): unknown rule (rules: {', '.join(RULES)})")

    def perceive(self, request: PerceptionRequest) -> PerceptionResult:
        """Segment the scene geometrically, its occluded pixels left out, and return the cluster the
        query's rule picks."""
        visible = request.unoccluded([np.ones(f.depth_m.shape, dtype=bool) for f in request.frames])
        clouds = [back_project(f.depth_m, f.camera, m) for f, m in zip(request.frames, visible, strict=True)]
        points = np.vstack([c.points for c in clouds])
        owner = np.concatenate([np.full(len(c.points), i) for i, c in enumerate(clouds)])
        pixels = np.vstack([c.pixels for c in clouds])
        clusters = self.join_occluded(self.clusters(points, request.query), request, owner, pixels)
        chosen = self.select(clusters, request)
        masks = []
        for i, frame in enumerate(request.frames):
            mask = np.zeros(frame.depth_m.shape, dtype=bool)
            sel = chosen.indices[owner[chosen.indices] == i]
            mask[pixels[sel, 0], pixels[sel, 1]] = True
            masks.append(mask)
        return cloud_from_masks(request.frames, masks, request.query, self.name, request.denoise)
