#include "synth/raycast.h"

#include <embree3/rtcore.h>

#include <limits>
#include <map>

#include "src/core/error.h"

namespace glamr::synth {

struct OcclusionTester::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  struct Entry {
    RTCGeometry geom = nullptr;
    unsigned geom_id = 0;
    Eigen::Index num_vertices = 0, num_faces = 0;
  };
  std::map<int, Entry> meshes;
  std::map<unsigned, int> owner;  // Embree geometry id -> our id
};

OcclusionTester::OcclusionTester() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw Error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
}

OcclusionTester::~OcclusionTester() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

void OcclusionTester::SetMesh(int id, const RowMatX3d& v, const RowMatX3i& f) {
  auto it = impl_->meshes.find(id);
  if (it != impl_->meshes.end() && (it->second.num_vertices != v.rows() || it->second.num_faces != f.rows())) {
    rtcDetachGeometry(impl_->scene, it->second.geom_id);
    impl_->owner.erase(it->second.geom_id);
    impl_->meshes.erase(it);
    it = impl_->meshes.end();
  }
  if (it == impl_->meshes.end()) {
    Impl::Entry e;
    e.geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    e.num_vertices = v.rows();
    e.num_faces = f.rows();
    rtcSetNewGeometryBuffer(e.geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), static_cast<size_t>(v.rows()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(e.geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), static_cast<size_t>(f.rows())));
    for (Eigen::Index t = 0; t < f.rows(); ++t)
      for (int k = 0; k < 3; ++k) ib[3 * t + k] = static_cast<unsigned>(f(t, k));
    e.geom_id = rtcAttachGeometry(impl_->scene, e.geom);
    rtcReleaseGeometry(e.geom);  // the scene holds it
    impl_->owner[e.geom_id] = id;
    it = impl_->meshes.emplace(id, e).first;
  }
  auto* vb = static_cast<float*>(rtcGetGeometryBufferData(it->second.geom, RTC_BUFFER_TYPE_VERTEX, 0));
  for (Eigen::Index i = 0; i < v.rows(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(v(i, k));
  rtcUpdateGeometryBuffer(it->second.geom, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(it->second.geom);
}

void OcclusionTester::Commit() {
  rtcCommitScene(impl_->scene);
  const RTCError err = rtcGetDeviceError(impl_->device);
  if (err != RTC_ERROR_NONE) throw MakeError("Embree: scene build failed (error ", static_cast<int>(err), ")");
}

bool OcclusionTester::Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to, int ignore_id) const {
  const Eigen::Vector3d d = to - from;
  float tnear = 0.0f;
  const float tfar = 1.0f - 1e-4f;
  for (int guard = 0; guard < 64; ++guard) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = static_cast<float>(from.x());
    rh.ray.org_y = static_cast<float>(from.y());
    rh.ray.org_z = static_cast<float>(from.z());
    rh.ray.dir_x = static_cast<float>(d.x());
    rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    const auto o = impl_->owner.find(rh.hit.geomID);
    if (o == impl_->owner.end() || o->second != ignore_id) return true;
    // Own surface: continue just past it.
    tnear = rh.ray.tfar + 1e-5f;
    if (tnear >= tfar) return false;
  }
  return false;
}

}  // namespace glamr::synth
