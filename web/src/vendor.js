// The libraries the report embeds, bundled by build.mjs into dist/vendor.js (one IIFE that
// sets window.uPlot and window.TDVendor = { THREE, OrbitControls }). Only what the report uses
// is imported, so esbuild drops the rest of three.js.
import uPlot from "uplot";
import {
  WebGLRenderer, Scene, PerspectiveCamera, OrthographicCamera, Color, AmbientLight,
  DirectionalLight, HemisphereLight, BoxGeometry, CylinderGeometry, PlaneGeometry,
  MeshLambertMaterial, MeshBasicMaterial, Mesh, InstancedMesh, Object3D, Group, Vector3,
  Quaternion, Matrix4, GridHelper, AxesHelper, DynamicDrawUsage, DoubleSide,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";

window.uPlot = uPlot;
window.TDVendor = {
  THREE: {
    WebGLRenderer, Scene, PerspectiveCamera, OrthographicCamera, Color, AmbientLight,
    DirectionalLight, HemisphereLight, BoxGeometry, CylinderGeometry, PlaneGeometry,
    MeshLambertMaterial, MeshBasicMaterial, Mesh, InstancedMesh, Object3D, Group, Vector3,
    Quaternion, Matrix4, GridHelper, AxesHelper, DynamicDrawUsage, DoubleSide,
  },
  OrbitControls,
};
