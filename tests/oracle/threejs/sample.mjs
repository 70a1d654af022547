#!/usr/bin/env node
// three.js r187 oracle for hecs-scene glTF sampling.
//
// Usage:
//   node tests/oracle/threejs/sample.mjs FILE.gltf|FILE.glb \
//       [--animation NAME|INDEX] [--times=T1,T2,...] [--weight W] [--no-loop]
//
// Loads the file with GLTFLoader.parse (a .glb as its ArrayBuffer; a .gltf as
// its JSON text, with every external buffer inlined as a data: URI first),
// plays animation N with an AnimationMixer / AnimationAction and, for each
// time, prints the pose of every glTF node in the format of
// `hecs-scene sample`.
//
// Time handling is hecs-scene's playback state, done here, not three.js's:
// looping (default) -> t mod L (plus L when negative, so t = L gives 0),
// --no-loop -> clamp(t, 0, L). The action's time is then set to that value
// and the mixer is updated with dt = 0, so three.js evaluates the clip at
// exactly that time (AnimationAction._updateTime returns this.time unchanged
// when dt is 0). --weight W is the action's weight; three.js then blends the
// sampled value with the node's original (rest) value with weight W
// (PropertyMixer: lerp for vectors, slerp for quaternions).
//
// Textures are not decoded (Node has no image decoder): a GLTFLoader plugin
// answers every texture with an empty THREE.Texture. That does not touch
// nodes, meshes, skins or animations.

import { readFileSync } from 'node:fs';
import { dirname, resolve, extname } from 'node:path';

// --- what Node lacks for GLTFLoader / FileLoader -----------------------------
if ( typeof globalThis.ProgressEvent === 'undefined' ) {

	globalThis.ProgressEvent = class ProgressEvent extends Event {

		constructor( type, init = {} ) {

			super( type );
			this.lengthComputable = !! init.lengthComputable;
			this.loaded = init.loaded || 0;
			this.total = init.total || 0;

		}

	};

}

if ( typeof globalThis.self === 'undefined' ) globalThis.self = globalThis;

const THREE = await import( 'three' );
const { GLTFLoader } = await import( 'three/examples/jsm/loaders/GLTFLoader.js' );

// --- arguments ----------------------------------------------------------------
function usage( msg ) {

	if ( msg ) process.stderr.write( msg + '\n' );
	process.stderr.write( 'usage: sample.mjs FILE [--animation NAME|INDEX] [--times=T1,T2,...] [--weight W] [--no-loop]\n' );
	process.exit( 2 );

}

const argv = process.argv.slice( 2 );
const opts = { file: null, animation: null, times: [ 0 ], weight: 1, loop: true };
for ( let i = 0; i < argv.length; i ++ ) {

	let a = argv[ i ];
	let value = null;
	const eq = a.indexOf( '=' );
	if ( a.startsWith( '--' ) && eq >= 0 ) {

		value = a.slice( eq + 1 );
		a = a.slice( 0, eq );

	}

	const next = () => {

		if ( value !== null ) return value;
		if ( i + 1 >= argv.length ) usage( `${a} needs a value` );
		return argv[ ++ i ];

	};

	switch ( a ) {

		case '--animation': opts.animation = next(); break;
		case '--times': opts.times = next().split( ',' ).filter( ( s ) => s.trim() !== '' ).map( Number ); break;
		case '--weight': opts.weight = Number( next() ); break;
		case '--no-loop': opts.loop = false; break;
		default:
			if ( a.startsWith( '--' ) || opts.file !== null ) usage( `unexpected argument ${a}` );
			opts.file = a;

	}

}

if ( opts.file === null ) usage( 'no file' );
if ( opts.times.some( ( t ) => ! Number.isFinite( t ) ) ) usage( 'bad --times' );
if ( ! Number.isFinite( opts.weight ) ) usage( 'bad --weight' );

// --- load -----------------------------------------------------------------------
const path = resolve( opts.file );
const bytes = readFileSync( path );
let data;
let json;
if ( extname( path ).toLowerCase() === '.glb' || bytes.subarray( 0, 4 ).toString( 'latin1' ) === 'glTF' ) {

	data = bytes.buffer.slice( bytes.byteOffset, bytes.byteOffset + bytes.byteLength );
	const jsonLength = bytes.readUInt32LE( 12 );
	json = JSON.parse( bytes.subarray( 20, 20 + jsonLength ).toString( 'utf8' ) );

} else {

	json = JSON.parse( bytes.toString( 'utf8' ) );
	for ( const buffer of json.buffers || [] ) {

		if ( buffer.uri !== undefined && ! buffer.uri.startsWith( 'data:' ) ) {

			const bin = readFileSync( resolve( dirname( path ), decodeURIComponent( buffer.uri ) ) );
			buffer.uri = 'data:application/octet-stream;base64,' + bin.toString( 'base64' );

		}

	}

	data = JSON.stringify( json );

}

class NoTextures {

	constructor( parser ) {

		this.parser = parser;
		this.name = 'HECS_ORACLE_no_textures';

	}

	loadTexture() {

		return Promise.resolve( new THREE.Texture() );

	}

}

const loader = new GLTFLoader();
loader.register( ( parser ) => new NoTextures( parser ) );
const gltf = await new Promise( ( res, rej ) => loader.parse( data, '', res, rej ) );

const scene = gltf.scene;
const nodeObjects = new Array( ( json.nodes || [] ).length ).fill( null );
scene.traverse( ( object ) => {

	const mapping = gltf.parser.associations.get( object );
	if ( mapping && mapping.nodes !== undefined && nodeObjects[ mapping.nodes ] === null ) nodeObjects[ mapping.nodes ] = object;

} );

// --- animation ------------------------------------------------------------------
let mixer = null;
let action = null;
let clip = null;
if ( opts.animation !== null ) {

	let index = gltf.animations.findIndex( ( c, i ) => ( json.animations[ i ].name ?? null ) === opts.animation );
	if ( index < 0 && /^\d+$/.test( opts.animation ) ) index = Number( opts.animation );
	if ( index < 0 || index >= gltf.animations.length ) usage( `no animation ${opts.animation}` );
	clip = gltf.animations[ index ];
	mixer = new THREE.AnimationMixer( scene );
	action = mixer.clipAction( clip );
	action.setLoop( opts.loop ? THREE.LoopRepeat : THREE.LoopOnce, Infinity );
	action.clampWhenFinished = true;
	action.weight = opts.weight;
	action.play();

}

function clipTime( t ) {

	const L = clip.duration;
	if ( ! ( L > 0 ) ) return 0;
	if ( opts.loop ) {

		let x = t % L; // fmod: the sign of t
		if ( x < 0 ) x += L;
		return x;

	}

	return Math.min( Math.max( t, 0 ), L );

}

// --- sample ----------------------------------------------------------------------
const num = ( v ) => ( Object.is( v, - 0 ) ? 0 : v );
const samples = [];
const p = new THREE.Vector3();
const q = new THREE.Quaternion();
const s = new THREE.Vector3();
for ( const t of opts.times ) {

	if ( mixer !== null ) {

		action.time = clipTime( t );
		mixer.update( 0 );

	}

	scene.updateMatrixWorld( true );
	const nodes = [];
	nodeObjects.forEach( ( object, index ) => {

		if ( object === null ) return; // not in the default scene
		object.matrixWorld.decompose( p, q, s );
		nodes.push( {
			index,
			name: json.nodes[ index ].name ?? null,
			local: {
				translation: object.position.toArray().map( num ),
				rotation: object.quaternion.toArray().map( num ),
				scale: object.scale.toArray().map( num ),
			},
			world: {
				translation: p.toArray().map( num ),
				rotation: q.toArray().map( num ),
				scale: s.toArray().map( num ),
				matrix: Array.from( object.matrixWorld.elements ).map( num ),
			},
		} );

	} );
	samples.push( { time: t, nodes } );

}

function dumps( doc ) {

	// 2-space JSON with number arrays on one line
	return JSON.stringify( doc, null, 2 ).replace( /\[\s+([-0-9.eE+,\s]+?)\s+\]/g,
		( _, body ) => '[' + body.split( ',' ).map( ( x ) => x.trim() ).join( ', ' ) + ']' );

}

const doc = {
	oracle: { tool: 'three.js', version: 'r' + THREE.REVISION, node: process.version },
	samples,
};
process.stdout.write( dumps( doc ) + '\n' );
