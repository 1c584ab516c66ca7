// celhull's `_OUTLINE_OFFSET` in three.js: draw every baked outline `px` pixels wide at every
// distance. Call it once on what GLTFLoader loaded from a file baked with `--offset-attribute`
// (the README quotes this file; the conformance suite draws with it).
export function outlineInPixels(root, renderer, px) {
  root.traverse((mesh) => {
    // GLTFLoader keeps a primitive's extras in geometry.userData, and a custom attribute
    // under its lower-cased name.
    const width = mesh.geometry?.userData?.celhull?.width;
    if (!mesh.isMesh || !width || !mesh.geometry.getAttribute('_outline_offset')) return;
    // Hulls of one colour share their outline material; each has its own width.
    const material = (mesh.material = mesh.material.clone());
    material.onBeforeCompile = (shader) => {
      shader.uniforms.outlinePx = { value: px };
      shader.uniforms.outlineWidth = { value: width };
      shader.uniforms.viewportHeight = { value: renderer.domElement.height };
      shader.vertexShader = shader.vertexShader
        .replace('#include <common>', `#include <common>
          attribute vec3 _outline_offset;
          uniform float outlinePx, outlineWidth, viewportHeight;`)
        .replace('#include <project_vertex>', `
          // The body position is the hull's less its offset; push it out again along the
          // offset by the world length of outlinePx pixels at its depth.
          vec3 outlineOffset = _outline_offset;
          #ifdef USE_SKINNING
            outlineOffset = (skinMatrix * vec4(outlineOffset, 0.0)).xyz;
          #endif
          vec4 bodyView = modelViewMatrix * vec4(transformed - outlineOffset, 1.0);
          vec3 offsetView = (modelViewMatrix * vec4(outlineOffset, 0.0)).xyz;
          float depth = isPerspectiveMatrix(projectionMatrix) ? -bodyView.z : 1.0;
          float perPixel = 2.0 * depth / (projectionMatrix[1][1] * viewportHeight);
          vec4 mvPosition = bodyView + vec4(offsetView * (outlinePx * perPixel / outlineWidth), 0.0);
          gl_Position = projectionMatrix * mvPosition;`);
    };
  });
}
